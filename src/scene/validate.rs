//! The rules of the format checked on a scene built in code, and the warnings of a legal
//! scene that is probably not what its author meant.

use super::{Scene, limits};
use crate::{Error, Result};

impl Scene {
    /// Checks every rule of the format on a scene built in code (a loaded scene has passed
    /// them already, with file positions in its errors).
    pub fn validate(&self) -> Result<()> {
        let invalid = |what: String| Error::Invalid(what);
        self.render
            .validate()
            .map_err(|e| invalid(format!("render: {e}")))?;
        self.camera
            .basis()
            .map_err(|e| invalid(format!("camera: {e}")))?;
        for m in &self.materials {
            m.validate()
                .map_err(|e| invalid(format!("material `{}`: {e}", m.name)))?;
        }
        for (i, o) in self.objects.iter().enumerate() {
            o.shape
                .validate()
                .map_err(|e| invalid(format!("object {i}: {e}")))?;
            if o.material.0 >= self.materials.len() {
                return Err(invalid(format!(
                    "object {i}: material id {} does not exist",
                    o.material.0
                )));
            }
        }
        for m in &self.meshes {
            m.validate()
                .map_err(|e| invalid(format!("mesh `{}`: {e}", m.name)))?;
            if let Some(id) = m.materials.iter().find(|id| id.0 >= self.materials.len()) {
                return Err(invalid(format!(
                    "mesh `{}`: material id {} does not exist",
                    m.name, id.0
                )));
            }
        }
        let mesh_bounds: Vec<crate::scene::aabb::Aabb> =
            self.meshes.iter().map(|m| m.bounds()).collect();
        for (i, inst) in self.instances.iter().enumerate() {
            if inst.mesh.0 >= self.meshes.len() {
                return Err(invalid(format!(
                    "instance {i}: mesh id {} does not exist",
                    inst.mesh.0
                )));
            }
            inst.transform
                .validate()
                .map_err(|e| invalid(format!("instance {i}: {e}")))?;
            if !inst.offset.is_finite() {
                return Err(invalid(format!("instance {i}: offset is not finite")));
            }
            if inst.material.is_some_and(|m| m.0 >= self.materials.len()) {
                return Err(invalid(format!("instance {i}: material id does not exist")));
            }
            let b = inst.placed_box(&mesh_bounds[inst.mesh.0]);
            let far = b.min.abs().max(b.max.abs()).max_element();
            if far.is_nan() || far > limits::MAX_COORDINATE {
                return Err(invalid(format!(
                    "instance {i}: its triangles reach {far:e} from the origin, past the limit of {:e}",
                    limits::MAX_COORDINATE
                )));
            }
        }
        if self.instances.len() > limits::MAX_INSTANCES {
            return Err(invalid(format!(
                "{} instances, past the limit of {}",
                self.instances.len(),
                limits::MAX_INSTANCES
            )));
        }
        let prims = self.objects.len() as u64 + self.instanced_triangles();
        if prims > limits::MAX_PRIMITIVES {
            return Err(invalid(format!(
                "{prims} primitives (objects and instanced triangles), past the limit of {}",
                limits::MAX_PRIMITIVES
            )));
        }
        for (i, l) in self.lights.iter().enumerate() {
            l.validate()
                .map_err(|e| invalid(format!("light {i}: {e}")))?;
        }
        Ok(())
    }

    /// Things that are legal but probably not what the author meant (no objects, no lights).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        if self.objects.is_empty() && self.instances.is_empty() {
            w.push("the scene has no objects: every pixel is the background".to_string());
        }
        if self.lights.is_empty() {
            w.push("the scene has no lights: only the ambient term lights it".to_string());
        }
        // Colours written in 0-255 (`color = [255, 0, 0]`): once, for the first such material.
        if let Some(m) = self.materials.iter().find(|m| {
            let c = m.color.to_array();
            m.color.max_element() >= 2.0 && c.iter().all(|v| v.fract() == 0.0 && *v <= 255.0)
        }) {
            w.push(format!(
                "material `{}` has colour {:?}: colours are linear values from 0 to 1 (a \
                 reflectance), not 0-255; divide by 255 (and decode sRGB) if that is what it is",
                crate::escape(&m.name, 60),
                m.color.to_array()
            ));
        }
        let r = &self.render;
        if r.is_adaptive() && r.samples > 1 {
            w.push(format!(
                "samples = {} is unused: adaptive sampling (adaptive = {}) places its own \
                 samples, at the corners of each pixel and of its splits",
                r.samples, r.adaptive
            ));
        }
        w
    }
}
