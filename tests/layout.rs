//! Host and shader cannot drift apart: every struct shared with Rust has, in naga's layout of
//! the composed WGSL, the size and member offsets of the #[repr(C)] Rust struct; and every
//! shader variant the host can compose parses and validates. No GPU needed.

use std::mem::{offset_of, size_of};

use naga::proc::Layouter;
use naga::valid::{Capabilities, ValidationFlags, Validator};
use whitted::gpu::layout;
use whitted::gpu::{ShaderChoice, ShaderKey, shader};

fn parse(src: &str) -> naga::Module {
    naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)))
}

fn validate(module: &naga::Module, src: &str) {
    Validator::new(ValidationFlags::all(), Capabilities::empty())
        .validate(module)
        .unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)));
}

/// (size, [(member, offset)]) of the WGSL struct `name`, from naga's Layouter.
fn wgsl_layout(module: &naga::Module, name: &str) -> (u32, Vec<(String, u32)>) {
    let mut layouter = Layouter::default();
    layouter.update(module.to_ctx()).expect("layout");
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no struct {name} in the shader"));
    let naga::TypeInner::Struct { members, .. } = &ty.inner else {
        panic!("{name} is not a struct");
    };
    let members = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
        .collect();
    (layouter[handle].size, members)
}

macro_rules! rust_layout {
    ($t:ty { $($f:ident),* $(,)? }) => {
        (
            size_of::<$t>() as u32,
            vec![$((stringify!($f).to_string(), offset_of!($t, $f) as u32)),*],
        )
    };
}

fn full_key() -> ShaderKey {
    ShaderKey {
        spheres: true,
        planes: true,
        triangles: true,
        lights: true,
        secondary: true,
        refractive: true,
        fresnel: true,
        stack_size: 6,
        naive_sphere: false,
        fixed_offset: None,
        baked: None,
        bvh: None,
        resumable: false,
    }
}

#[test]
fn shared_structs_have_the_same_layout_on_both_sides() {
    let mut key = full_key();
    key.bvh = Some(8);
    let src = shader::trace_source(&key, None);
    let module = parse(&src);
    let cases = [
        (
            "Params",
            rust_layout!(layout::Params {
                right,
                tan_half_fov,
                up,
                aspect,
                forward,
                _pad0,
                background,
                min_weight,
                ambient,
                _pad2,
                width,
                height,
                samples,
                max_depth,
                tile_x,
                tile_y,
                tile_w,
                tile_h,
                n_spheres,
                n_planes,
                n_triangles,
                n_lights,
                sample_start,
                sample_count,
                n_nodes,
                budget,
                eye,
                resume,
            }),
        ),
        (
            "Sphere",
            rust_layout!(layout::Sphere {
                center,
                radius,
                material,
                _pad0,
                _pad1,
                _pad2
            }),
        ),
        (
            "Plane",
            rust_layout!(layout::Plane {
                point,
                material,
                normal,
                _pad0
            }),
        ),
        (
            "Triangle",
            rust_layout!(layout::Triangle {
                v0,
                material,
                v1,
                normal_oct,
                v2,
                _pad0
            }),
        ),
        (
            "Material",
            rust_layout!(layout::Material {
                color,
                kind,
                tint,
                ior,
                ambient,
                diffuse,
                specular,
                shininess,
                shadow,
                fresnel,
                _pad0,
                _pad1
            }),
        ),
        (
            "Light",
            rust_layout!(layout::Light {
                position,
                _pad0,
                radiance,
                _pad1
            }),
        ),
        (
            "WideNode",
            rust_layout!(layout::WideNode {
                lo_x,
                lo_y,
                lo_z,
                hi_x,
                hi_y,
                hi_z,
                child
            }),
        ),
        (
            "PixelOut",
            rust_layout!(layout::PixelOut {
                sum,
                rays,
                loops,
                suspended,
                lost,
                done,
                nodes,
                prims,
                _pad0,
                _pad1
            }),
        ),
    ];
    for (name, rust) in cases {
        assert_eq!(wgsl_layout(&module, name), rust, "struct {name}");
    }
}

#[test]
fn resume_records_have_the_size_the_host_allocates() {
    // The host never reads a record, but sizes the buffer of a tile's records.
    for stack_size in [1, 6, 65] {
        for bvh in [None, Some(24)] {
            let key = ShaderKey {
                stack_size,
                fresnel: stack_size > 1,
                bvh,
                resumable: true,
                ..full_key()
            };
            let module = parse(&shader::trace_source(&key, None));
            let (size, _) = wgsl_layout(&module, "Resume");
            assert_eq!(
                size as u64,
                whitted::gpu::budget::resume_record_bytes(&key),
                "{key:?}"
            );
        }
    }
}

#[test]
fn the_layout_check_notices_a_drift() {
    // Negative control: the same comparison on a WGSL struct with one member moved.
    let src = shader::trace_source(&full_key(), None).replace(
        "struct Light {\n    position: vec3<f32>,\n    _pad0: u32,",
        "struct Light {\n    _pad0: u32,\n    position: vec3<f32>,",
    );
    let module = parse(&src);
    let rust = rust_layout!(layout::Light {
        position,
        _pad0,
        radiance,
        _pad1
    });
    assert_ne!(wgsl_layout(&module, "Light"), rust);
}

#[test]
fn every_shader_variant_parses_and_validates() {
    let keys = ShaderKey::all(&[1, 2, 65]);
    assert!(keys.len() > 40, "{}", keys.len());
    for key in keys {
        let src = shader::trace_source(&key, None);
        let module = parse(&src);
        validate(&module, &src);
        // Code for a missing primitive kind is left out, bindings and all.
        assert_eq!(
            src.contains("var<storage, read> spheres"),
            key.spheres,
            "{key:?}"
        );
        assert_eq!(
            src.contains("var<storage, read> triangles"),
            key.triangles,
            "{key:?}"
        );
        assert_eq!(
            src.contains("fn refract_dir") && src.contains("r.ok"),
            key.refractive,
            "{key:?}"
        );
    }
    let src = shader::samples_source();
    validate(&parse(&src), &src);
}

#[test]
fn keys_follow_the_scene() {
    let mut cornell = whitted::Scene::builtin("cornell").unwrap();
    let key = ShaderKey::for_scene(&layout::pack(&cornell).unwrap());
    assert_eq!(
        key,
        ShaderKey {
            spheres: true,
            planes: false,
            triangles: true,
            lights: true,
            secondary: true,
            refractive: true,
            fresnel: false,
            stack_size: 1,
            naive_sphere: false,
            fixed_offset: None,
            baked: None,
            bvh: None,
            resumable: false,
        }
    );
    cornell.render.max_depth = 0;
    let key = ShaderKey::for_scene(&layout::pack(&cornell).unwrap());
    assert!(!key.secondary && !key.refractive);
    let fresnel = whitted::Scene::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/scenes/parity/fresnel.toml"
    ))
    .unwrap();
    let key = ShaderKey::for_scene(&layout::pack(&fresnel).unwrap());
    assert!(key.fresnel);
    assert_eq!(key.stack_size, fresnel.render.max_depth + 1);
}

#[test]
fn a_tree_of_triangles_alone_names_them_in_storage_order() {
    // The shader reads no reference list for such a tree: leaf slot i is triangle i.
    let s = whitted::bench::mesh_scene(2_000, 8, 8);
    let p = layout::pack(&s).unwrap();
    assert!(p.spheres.is_empty() && !p.nodes.is_empty());
    assert!(p.refs.iter().enumerate().all(|(i, &r)| r == i as u32));
}

#[test]
fn the_wide_tree_holds_every_leaf_of_the_binary_one_once() {
    let s = whitted::bench::mesh_scene(5_000, 8, 8);
    let p = layout::pack(&s).unwrap();
    let mut binary: Vec<(u32, u32)> = p
        .nodes
        .iter()
        .filter(|n| n.count > 0)
        .map(|n| (n.first, n.count))
        .collect();
    let mut wide = Vec::new();
    let mut depth = 0;
    let mut stack = vec![(0u32, 1u32)];
    while let Some((i, d)) = stack.pop() {
        depth = depth.max(d);
        let w = &p.wide[i as usize];
        for k in 0..4 {
            if w.lo_x[k] > w.hi_x[k] {
                continue; // an unused slot
            }
            let c = w.child[k];
            if c & layout::WIDE_LEAF != 0 {
                wide.push((c & 0x0fff_ffff, ((c >> 28) & 7) + 1));
            } else {
                stack.push((c, d + 1));
            }
        }
    }
    binary.sort();
    wide.sort();
    assert_eq!(binary, wide);
    assert_eq!(depth, p.wide_depth);
    // Four children per node where the binary tree has them: about half the binary depth.
    assert!(
        p.wide_depth * 2 <= p.bvh_depth + 2,
        "{} {}",
        p.wide_depth,
        p.bvh_depth
    );
}

#[test]
fn packing_is_camera_relative_in_f64() {
    let s = whitted::Scene::builtin("cornell").unwrap();
    let near = layout::pack(&s).unwrap();
    let far = layout::pack(&whitted::bench::translated(&s, 1e5)).unwrap();
    // Moving by 1e5 and back in f64 changes a coordinate by about 1e-11, far below what f32
    // resolves, so the camera-relative f32 data are identical.
    assert_eq!(near, far);
}

#[test]
fn baked_and_generic_shaders_validate_for_every_test_scene() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes");
    let mut scenes = vec![whitted::Scene::builtin("cornell").unwrap()];
    for dir in ["parity", "hard"] {
        let mut paths: Vec<_> = std::fs::read_dir(format!("{root}/{dir}"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        paths.sort();
        scenes.extend(paths.iter().map(|p| whitted::Scene::load(p).unwrap()));
    }
    assert!(scenes.len() >= 20);
    for s in &scenes {
        let p = layout::pack(s).unwrap();
        for choice in [
            ShaderChoice::Generic,
            ShaderChoice::Specialised,
            ShaderChoice::Baked,
        ] {
            let key = ShaderKey::choose(&p, choice);
            let src = shader::trace_source(&key, Some(&p));
            validate(&parse(&src), &src);
            let baked = choice == ShaderChoice::Baked;
            assert_eq!(key.baked.is_some(), baked);
            // A baked shader reads no primitive from a buffer.
            assert_eq!(
                src.contains("var<storage, read> triangles"),
                !baked && key.triangles
            );
        }
    }
}
