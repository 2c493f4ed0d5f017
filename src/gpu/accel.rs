//! The hardware traversal's acceleration structures (`[render] accel = "hardware"`): one
//! bottom-level structure for the scene's own spheres and triangles, one per instanced mesh,
//! and a top level placing each instance's mesh and the scene's structure once.
//!
//! Every primitive enters as a box (AABB geometry), not as a hardware triangle: the hardware's
//! triangle test has neither the edge tolerance nor the tie rule, and what it misses near an
//! edge no later test can bring back. A box only has to hold its primitive, so the shader
//! tests each candidate with the project's own tests (ray_query.wgsl, `rq_query`) and the
//! images follow the software traversal's rules. The boxes are widened by [`PAD`] of the
//! scene's extent (in each mesh's own space, of the extent as that space sees it): the
//! hardware moves a ray into an instance's space with its own rounding, and tests boxes with
//! its own slab test; the margin, far above f32's rounding of either, keeps a primitive that
//! lies on its box's face (an axis-aligned wall) a candidate.

use glam::{DMat3, DVec3};

use super::GpuRenderer;
use super::layout::Packed;
use crate::{Error, Result};

/// How far each box is widened on every side, relative to the scene's extent (the largest
/// coordinate of its primitives, lights and camera from its origin): 2^-15, some 250 times
/// f32's rounding of a coordinate of that size.
pub const PAD: f64 = 1.0 / 32768.0;

pub use super::layout::{KIND_MESH, KIND_NOTHING};
use super::primitive::Primitive;

/// One box of AABB geometry, as the structures read it (24 bytes: min, then max).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Aabb {
    /// The lower corner.
    pub min: [f32; 3],
    /// The upper corner.
    pub max: [f32; 3],
}

impl Aabb {
    /// The box from `lo` to `hi` widened by `pad` on every side, rounded outwards to f32.
    fn widened(lo: DVec3, hi: DVec3, pad: f64) -> Aabb {
        let down = |v: f64| next_down((v - pad) as f32, v - pad);
        let up = |v: f64| next_up((v + pad) as f32, v + pad);
        Aabb {
            min: [down(lo.x), down(lo.y), down(lo.z)],
            max: [up(hi.x), up(hi.y), up(hi.z)],
        }
    }
}

/// `f` (a rounding of `exact`) moved down to at most `exact`.
fn next_down(f: f32, exact: f64) -> f32 {
    if (f as f64) <= exact {
        f
    } else {
        f32::from_bits(if f > 0.0 {
            f.to_bits() - 1
        } else if f == 0.0 {
            0x8000_0001
        } else {
            f.to_bits() + 1
        })
    }
}

/// `f` (a rounding of `exact`) moved up to at least `exact`.
fn next_up(f: f32, exact: f64) -> f32 {
    -next_down(-f, -exact)
}

fn v(a: [f32; 3]) -> DVec3 {
    DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64)
}

/// The linear part and translation of a placement row-major 3x4 matrix.
fn split(m: &[f32; 12]) -> (DMat3, DVec3) {
    let r = |i: usize| DVec3::new(m[4 * i] as f64, m[4 * i + 1] as f64, m[4 * i + 2] as f64);
    (
        DMat3::from_cols(r(0), r(1), r(2)).transpose(),
        DVec3::new(m[3] as f64, m[7] as f64, m[11] as f64),
    )
}

/// The triangles of each instanced mesh: (first, count) in `triangles`, in order, each mesh
/// once (its triangles follow the scene's own, mesh after mesh).
pub fn mesh_ranges(p: &Packed) -> Vec<(u32, u32)> {
    let mut firsts: Vec<u32> = p.instances.iter().map(|i| i.first).collect();
    firsts.sort_unstable();
    firsts.dedup();
    let ends = firsts
        .iter()
        .skip(1)
        .copied()
        .chain([p.triangles.len() as u32]);
    firsts.iter().zip(ends).map(|(&f, e)| (f, e - f)).collect()
}

fn triangle_box(p: &Packed, i: usize) -> (DVec3, DVec3) {
    let t = &p.triangles[i];
    let (a, b, c) = (v(t.v0), v(t.v1), v(t.v2));
    (a.min(b).min(c), a.max(b).max(c))
}

/// The scene's extent: the largest coordinate, from its origin, of the camera, the lights,
/// the spheres and triangles and every instance's placed box.
pub fn extent(p: &Packed) -> f64 {
    let mut r = v(p.params.eye).abs().max_element();
    for l in &p.lights {
        r = r.max(v(l.position).abs().max_element());
    }
    for k in Primitive::ALL {
        for (lo, hi) in k.boxes(p) {
            r = r.max(lo.abs().max(hi.abs()).max_element());
        }
    }
    let ranges = mesh_ranges(p);
    let boxes: Vec<(DVec3, DVec3)> = ranges
        .iter()
        .map(|&(f, n)| {
            (f as usize..(f + n) as usize)
                .map(|i| triangle_box(p, i))
                .fold((DVec3::MAX, DVec3::MIN), |(a, b), (lo, hi)| {
                    (a.min(lo), b.max(hi))
                })
        })
        .collect();
    for (inst, m) in p.instances.iter().zip(&p.placements) {
        let Ok(k) = ranges.binary_search_by_key(&inst.first, |r| r.0) else {
            continue;
        };
        let (lo, hi) = boxes[k];
        let (lin, at) = split(m);
        for c in 0..8 {
            let corner = DVec3::new(
                if c & 1 == 0 { lo.x } else { hi.x },
                if c & 2 == 0 { lo.y } else { hi.y },
                if c & 4 == 0 { lo.z } else { hi.z },
            );
            r = r.max((lin * corner + at).abs().max_element());
        }
    }
    if r.is_finite() && r > 0.0 { r } else { 1.0 }
}

/// The boxes of the scene's own structures: the primitives of each tree kind, in the kind
/// table's order, each kind's in the order of its records (by which the shader names them:
/// the candidate's primitive index).
pub fn loose_boxes(p: &Packed, extent: f64) -> Vec<(Primitive, Vec<Aabb>)> {
    let pad = PAD * extent;
    (Primitive::ALL.into_iter())
        .filter(|k| k.ref_code().is_some())
        .map(|k| {
            let boxes = k.boxes(p).into_iter();
            (
                k,
                boxes.map(|(lo, hi)| Aabb::widened(lo, hi, pad)).collect(),
            )
        })
        .collect()
}

/// The boxes of the mesh whose triangles are `first .. first + count`, in its own space,
/// widened by PAD of the scene's extent as seen from that space through the instances that
/// place it: the largest coordinate a ray there can have is bounded by the inverse map's row
/// norms times the scene's extent, plus its translation; times the placement's condition
/// number, which scales the rounding of the hardware's own inverse.
pub fn mesh_boxes(p: &Packed, (first, count): (u32, u32), extent: f64) -> Vec<Aabb> {
    let mut seen = 0f64;
    for (i, m) in p.instances.iter().zip(&p.placements) {
        if i.first != first {
            continue;
        }
        // The hardware inverts the f32 placement itself: its rounding grows with the
        // placement's condition number (at most the product of the two maps' norms).
        let norm = |rows: [[f32; 3]; 3]| {
            rows.iter()
                .map(|r| r.iter().map(|x| x.abs() as f64).sum::<f64>())
                .fold(0.0, f64::max)
        };
        let w = [i.w0, i.w1, i.w2].map(|r| [r[0], r[1], r[2]]);
        let placed = [0, 4, 8].map(|k| [m[k], m[k + 1], m[k + 2]]);
        let condition = (norm(w) * norm(placed)).max(1.0);
        let shift = [i.w0[3], i.w1[3], i.w2[3]].map(|x| (x as f64).abs());
        let reach = norm(w) * extent + shift.into_iter().fold(0.0, f64::max);
        seen = seen.max(reach * condition);
    }
    let range = first as usize..(first + count) as usize;
    for i in range.clone() {
        let (lo, hi) = triangle_box(p, i);
        seen = seen.max(lo.abs().max(hi.abs()).max_element());
    }
    let pad = PAD * seen;
    range
        .map(|i| {
            let (lo, hi) = triangle_box(p, i);
            Aabb::widened(lo, hi, pad)
        })
        .collect()
}

/// The structures of one render: the top level the shader binds, and what it refers to.
pub(super) struct Structures {
    pub(super) tlas: wgpu::Tlas,
    _blas: Vec<wgpu::Blas>,
    _buffers: Vec<wgpu::Buffer>,
}

/// The boxes of every bottom-level structure of `p`: one per instanced mesh (in the order of
/// `ranges`), then the scene's own spheres and triangles, each in a structure of its own, told
/// apart by the kind in the top level's custom data (RQ_* in ray_query.wgsl); a scene of
/// planes alone still binds a top level: one box that names nothing. Returns them with the
/// scene's own structures, (index in the boxes, kind).
fn geometry(p: &Packed, ranges: &[(u32, u32)], extent: f64) -> (Vec<Vec<Aabb>>, Vec<(usize, u32)>) {
    let mut geometry: Vec<Vec<Aabb>> = ranges.iter().map(|&r| mesh_boxes(p, r, extent)).collect();
    let mut own: Vec<(usize, u32)> = Vec::new();
    for (kind, boxes) in loose_boxes(p, extent) {
        if let (Some(code), false) = (kind.ref_code(), boxes.is_empty()) {
            own.push((geometry.len(), code));
            geometry.push(boxes);
        }
    }
    if geometry.is_empty() {
        own.push((geometry.len(), KIND_NOTHING));
        geometry.push(vec![Aabb {
            min: [0.0; 3],
            max: [0.0; 3],
        }]);
    }
    (geometry, own)
}

/// The sizes of the bottom-level structures of `geometry`, one geometry of boxes each.
fn blas_sizes(geometry: &[Vec<Aabb>]) -> Vec<wgpu::BlasAABBGeometrySizeDescriptor> {
    geometry
        .iter()
        .map(|g| wgpu::BlasAABBGeometrySizeDescriptor {
            primitive_count: g.len() as u32,
            // Each candidate once: a primitive tested twice would tie with itself.
            flags: wgpu::AccelerationStructureGeometryFlags::NO_DUPLICATE_ANY_HIT_INVOCATION,
        })
        .collect()
}

impl GpuRenderer {
    /// Builds the structures of `p` (packed with its tree's order, [`super::layout::pack_tree`])
    /// and waits for the build; a scene past the adapter's limits is refused first, in one
    /// line that names the limit.
    pub(super) fn build_structures(&self, p: &Packed) -> Result<Structures> {
        let extent = extent(p);
        let ranges = mesh_ranges(p);
        let (geometry, own) = geometry(p, &ranges, extent);
        let instances = self.check_structure_limits(p, &geometry, own.len())?;
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let sizes = blas_sizes(&geometry);
        let buffers = self.box_buffers(&geometry);
        let blas = self.create_blas(&sizes);
        let mut tlas = self.device.create_tlas(&wgpu::CreateTlasDescriptor {
            label: Some("whitted top level"),
            max_instances: instances,
            flags: wgpu::AccelerationStructureFlags::PREFER_FAST_TRACE,
            update_mode: wgpu::AccelerationStructureUpdateMode::Build,
        });
        self.place_instances(&mut tlas, p, &ranges, &blas, &own, extent)?;
        let entries: Vec<wgpu::BlasBuildEntry> = blas
            .iter()
            .zip(&sizes)
            .zip(&buffers)
            .map(|((b, size), buffer)| wgpu::BlasBuildEntry {
                blas: b,
                geometry: wgpu::BlasGeometries::AabbGeometries(vec![wgpu::BlasAabbGeometry {
                    size,
                    stride: std::mem::size_of::<Aabb>() as u64,
                    aabb_buffer: buffer,
                    primitive_offset: 0,
                }]),
            })
            .collect();
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("acceleration structures"),
            });
        encoder.build_acceleration_structures(entries.iter(), [&tlas]);
        let index = self.queue.submit([encoder.finish()]);
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!(
                "building the acceleration structures failed: {}",
                e.to_string().lines().collect::<Vec<_>>().join(" ")
            )));
        }
        self.wait(index, "building the acceleration structures")?;
        Ok(Structures {
            tlas,
            _blas: blas,
            _buffers: buffers,
        })
    }

    /// Refuses structures past the adapter's limits (the top level's entries: the instances
    /// and the scene's `own` structures; the boxes of the largest bottom level), before
    /// anything is built; returns the top level's entries.
    fn check_structure_limits(
        &self,
        p: &Packed,
        geometry: &[Vec<Aabb>],
        own: usize,
    ) -> Result<u32> {
        let limits = self.device.limits();
        let instances = (p.instances.len() + own) as u64;
        if instances > limits.max_tlas_instance_count as u64 {
            return Err(Error::Limits(format!(
                "the scene's {} instances and its own primitives need {instances} entries in a \
                 top-level acceleration structure; this GPU takes at most {} ({}); render with \
                 accel = \"software\"",
                p.instances.len(),
                limits.max_tlas_instance_count,
                self.info.name
            )));
        }
        if let Some(most) = geometry.iter().map(|g| g.len()).max()
            && most as u64 > limits.max_blas_primitive_count as u64
        {
            return Err(Error::Limits(format!(
                "a bottom-level acceleration structure of the scene needs {most} boxes; this \
                 GPU takes at most {} ({}); render with accel = \"software\"",
                limits.max_blas_primitive_count, self.info.name
            )));
        }
        Ok(instances as u32)
    }

    /// One buffer of boxes for each bottom-level structure, its build's input.
    fn box_buffers(&self, geometry: &[Vec<Aabb>]) -> Vec<wgpu::Buffer> {
        use wgpu::util::DeviceExt;
        geometry
            .iter()
            .map(|g| {
                self.device
                    .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("acceleration structure boxes"),
                        contents: bytemuck::cast_slice(g),
                        usage: wgpu::BufferUsages::BLAS_INPUT,
                    })
            })
            .collect()
    }

    /// The (unbuilt) bottom-level structures of the given sizes.
    fn create_blas(&self, sizes: &[wgpu::BlasAABBGeometrySizeDescriptor]) -> Vec<wgpu::Blas> {
        sizes
            .iter()
            .map(|s| {
                self.device.create_blas(
                    &wgpu::CreateBlasDescriptor {
                        label: Some("whitted bottom level"),
                        flags: wgpu::AccelerationStructureFlags::PREFER_FAST_TRACE,
                        update_mode: wgpu::AccelerationStructureUpdateMode::Build,
                    },
                    wgpu::BlasGeometrySizeDescriptors::AABBs {
                        descriptors: vec![s.clone()],
                    },
                )
            })
            .collect()
    }

    /// Fills the top level: each instance's mesh structure at its placement (shifted under
    /// [`super::Fault::ShiftedPlacements`]), then the scene's `own` structures where they are.
    fn place_instances(
        &self,
        tlas: &mut wgpu::Tlas,
        p: &Packed,
        ranges: &[(u32, u32)],
        blas: &[wgpu::Blas],
        own: &[(usize, u32)],
        extent: f64,
    ) -> Result<()> {
        let identity = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        for (k, inst) in p.instances.iter().enumerate() {
            let mesh = ranges
                .binary_search_by_key(&inst.first, |r| r.0)
                .map_err(|_| Error::Gpu(format!("instance {k}: its mesh has no structure")))?;
            let mut placement = p.placements.get(k).copied().unwrap_or(identity);
            if self.fault == Some(super::Fault::ShiftedPlacements) {
                // The negative control: the structure's boxes moved off the triangles the
                // shader tests (by a tenth of the scene's extent along x).
                placement[3] += (0.1 * extent) as f32;
            }
            if let Some(slot) = tlas.get_mut_single(k) {
                *slot = Some(wgpu::TlasInstance::new(
                    &blas[mesh],
                    placement,
                    KIND_MESH,
                    0xff,
                ));
            }
        }
        for (k, &(g, kind)) in own.iter().enumerate() {
            if let Some(slot) = tlas.get_mut_single(p.instances.len() + k) {
                *slot = Some(wgpu::TlasInstance::new(&blas[g], identity, kind, 0xff));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn widened_boxes_hold_their_corners_and_the_margin() {
        let b = Aabb::widened(
            DVec3::new(0.1, -0.3, 1e-9),
            DVec3::new(0.7, -0.3, 2.0),
            1e-6,
        );
        assert!((b.min[0] as f64) <= 0.1 - 1e-6 && (b.max[0] as f64) >= 0.7 + 1e-6);
        // A flat box (a wall) gets its thickness from the margin alone.
        assert!((b.min[1] as f64) <= -0.3 - 1e-6 && (b.max[1] as f64) >= -0.3 + 1e-6);
        assert!((b.min[2] as f64) <= 1e-9 - 1e-6);
        // Rounded outwards where f32 cannot hold the bound.
        assert_eq!(
            next_down(0.1f64 as f32, 0.1),
            f32::from_bits((0.1f32).to_bits() - 1)
        );
        assert_eq!(next_up(0.1f32, 0.1), 0.1f32);
        assert_eq!(next_down(0.0, -1e-50), -f32::from_bits(1));
    }
}
