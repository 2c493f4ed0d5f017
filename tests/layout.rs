//! Host and shader cannot drift apart: every struct shared with Rust has, in naga's layout of
//! the composed WGSL, the size and member offsets of the #[repr(C)] Rust struct; and every
//! shader variant the host can compose parses and validates. No GPU needed.

use naga::proc::Layouter;
use naga::valid::{Capabilities, ValidationFlags, Validator};
use whitted::glam::DVec3;
use whitted::gpu::layout::{self, GpuStruct, wgsl::WgslValue};
use whitted::gpu::primitive::Primitive;
use whitted::gpu::{ShaderChoice, ShaderKey, shader};

fn parse(src: &str) -> naga::Module {
    naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)))
}

fn validate(module: &naga::Module, src: &str) {
    // Ray queries only for the variants of the hardware traversal, which enable them.
    let caps = if src.starts_with("enable wgpu_ray_query;") {
        Capabilities::RAY_QUERY
    } else {
        Capabilities::empty()
    };
    Validator::new(ValidationFlags::all(), caps)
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

fn full_key() -> ShaderKey {
    // Everything on, a stack of 6, no BVH: the first of `all` is everything off.
    ShaderKey::full(6, crate::common::keys::all_keys(&[1]).remove(0))
}

#[test]
fn shared_structs_have_the_same_layout_on_both_sides() {
    // The WGSL declarations are composed from the Rust field lists (src/gpu/layout/structs.rs);
    // naga's layout of them must be the Rust one, member by member, in every variant.
    let mut bvh = full_key();
    bvh.bvh = Some(8);
    let mut instances = bvh;
    instances.instances = true;
    for key in [
        full_key(),
        bvh,
        instances,
        crate::common::keys::all_keys(&[1]).remove(0),
    ] {
        let module = parse(&shader::trace_source(&key, None));
        layout::check_module(&module).unwrap_or_else(|e| panic!("{key:?}: {e}"));
    }
    assert_eq!(
        layout::layouts().len(),
        10,
        "every shared struct is checked"
    );
}

#[test]
fn the_state_has_the_layout_the_host_computes() {
    // The host never reads a resume record (the shader's whole State), but sizes the buffer
    // of a tile's records from the field list of src/gpu/state.rs; naga's layout of
    // every state struct must be the one computed there, in every variant.
    for stack_size in [1, 6, 65] {
        for (bvh, smooth) in [
            (None, false),
            (Some(24), false),
            (None, true),
            (Some(24), true),
        ] {
            let key = ShaderKey {
                stack_size,
                fresnel: stack_size > 1,
                bvh,
                smooth,
                resumable: true,
                ..full_key()
            };
            let module = parse(&shader::trace_source(&key, None));
            whitted::gpu::state::check_state(&module, &key)
                .unwrap_or_else(|e| panic!("{key:?}: {e}"));
            let (size, _) = wgsl_layout(&module, "State");
            assert_eq!(
                size as u64,
                whitted::gpu::state::record_bytes(&key),
                "{key:?}"
            );
        }
    }
    // With instances, the query keeps the instance it is in.
    let mut key = full_key();
    key.bvh = Some(8);
    key.instances = true;
    let module = parse(&shader::trace_source(&key, None));
    whitted::gpu::state::check_state(&module, &key).unwrap();
    let members = whitted::gpu::state::layout(&key, "Query").members;
    assert!(members.iter().any(|&(n, _)| n == "inst"), "{members:?}");
    // A negative control: a copy with two members of State swapped fails, naming the struct.
    let src = shader::trace_source(&key, None);
    let module = parse(&swap_members(&src, "State", "sample", "phase"));
    let e = whitted::gpu::state::check_state(&module, &key).expect_err("a swapped copy passes");
    assert!(e.starts_with("struct State: computed"), "{e}");
}

/// `src` with the member lines `first` and `second` of `struct name` swapped.
fn swap_members(src: &str, name: &str, first: &str, second: &str) -> String {
    let start = src.find(&format!("struct {name} {{")).expect("the struct");
    let end = start + src[start..].find("\n}").expect("its end");
    let body = &src[start..end];
    let (a, b) = (format!("    {first}: "), format!("    {second}: "));
    let line = |m: &str| {
        let i = body.find(m).unwrap_or_else(|| panic!("member {m}"));
        body[i..].split_inclusive('\n').next().unwrap().to_string()
    };
    let (la, lb) = (line(&a), line(&b));
    let swapped = body
        .replace(&la, "\u{1}")
        .replace(&lb, &la)
        .replace('\u{1}', &lb);
    assert_ne!(swapped, body);
    format!("{}{swapped}{}", &src[..start], &src[end..])
}

#[test]
fn the_layout_check_notices_a_drift() {
    // Negative controls: a copy of the composed WGSL with two members of one struct swapped
    // (of the same type, so that the shader still validates) fails the check, naming them.
    let src = shader::trace_source(&full_key(), None);
    for (name, a, b) in [
        ("Material", "ior", "ambient"),
        ("Light", "position", "radiance"),
        ("Params", "width", "height"),
    ] {
        let module = parse(&swap_members(&src, name, a, b));
        validate(&module, &src);
        let e = layout::check_module(&module).expect_err("a swapped copy passes");
        assert!(
            e.starts_with(&format!("struct {name}: Rust has `{a}`")),
            "{e}"
        );
    }
    // A member dropped from the copy: the count differs (the size need not: PixelOut stays 48
    // bytes at its 16-byte alignment).
    let short = src.replacen("    _pad1: u32,\n}", "}", 1);
    let e = layout::check_module(&parse(&short)).expect_err("a shorter copy passes");
    assert!(
        e.contains("10 members in 48 bytes, the shader 9 in 48"),
        "{e}"
    );
    // A member retyped in the copy, names and order kept: only naga's alignment rules move
    // it (a vec2 aligns to 8 bytes, so it lands at 16 where Rust has the f32 at 12).
    let retyped = src.replacen("    tan_half_fov: f32,", "    tan_half_fov: vec2<f32>,", 1);
    let e = layout::check_module(&parse(&retyped)).expect_err("a retyped copy passes");
    assert!(
        e.starts_with("struct Params: Rust has `tan_half_fov` at byte 12, the shader `tan_half_fov` at byte 16"),
        "{e}"
    );
}

/// The 32-bit words of an expression of literals (a struct, vector or scalar, f32s as
/// `bitcast`s of their bits), in member order.
fn words(arena: &naga::Arena<naga::Expression>, e: naga::Handle<naga::Expression>) -> Vec<u32> {
    match &arena[e] {
        naga::Expression::Literal(naga::Literal::F32(v)) => vec![v.to_bits()],
        naga::Expression::Literal(naga::Literal::U32(v)) => vec![*v],
        naga::Expression::As {
            expr,
            convert: None,
            ..
        } => words(arena, *expr),
        naga::Expression::Compose { components, .. } => {
            components.iter().flat_map(|c| words(arena, *c)).collect()
        }
        other => panic!("unexpected expression {other:?}"),
    }
}

/// The words of each member of `v` at its Rust offset, in member order.
fn rust_words<T: GpuStruct>(v: &T) -> Vec<u32> {
    let bytes = bytemuck::bytes_of(v);
    let width = |wgsl: &str| match wgsl {
        "f32" | "u32" => 1,
        "vec3<f32>" => 3,
        _ => 4,
    };
    T::members()
        .iter()
        .flat_map(|m| {
            (0..width(m.wgsl)).map(move |k| {
                let at = m.offset + 4 * k;
                u32::from_ne_bytes(bytes[at..at + 4].try_into().unwrap())
            })
        })
        .collect()
}

/// A value of `T` whose every word differs, each a normal f32 as well.
fn distinct<T: GpuStruct>() -> T {
    let n = std::mem::size_of::<T>() / 4;
    let words: Vec<u32> = (0..n).map(|i| (1.0 + i as f32 / 8.0).to_bits()).collect();
    bytemuck::pod_read_unaligned(bytemuck::cast_slice(&words))
}

/// What naga makes of `literal`, the value of type `name` a function returns.
fn evaluated(name: &str, literal: &str) -> Vec<u32> {
    let src = format!(
        "{}\nfn value() -> {name} {{\n    return {literal};\n}}\n",
        layout::declarations()
    );
    let module = parse(&src);
    let (_, f) = module.functions.iter().next().expect("the function");
    let returned = f.body.iter().find_map(|s| match s {
        naga::Statement::Return { value: Some(v) } => Some(*v),
        _ => None,
    });
    words(&f.expressions, returned.expect("a return"))
}

fn baked_matches<T: GpuStruct>() {
    let v = distinct::<T>();
    assert_eq!(
        evaluated(T::NAME, &v.literal()),
        rust_words(&v),
        "{}",
        T::NAME
    );
}

#[test]
fn baked_constructors_put_every_field_in_its_member() {
    // The baked shader's constants, as naga evaluates them, hold the bytes the storage
    // buffers hold, member by member.
    baked_matches::<layout::Params>();
    baked_matches::<layout::PixelOut>();
    baked_matches::<layout::Sphere>();
    baked_matches::<layout::Plane>();
    baked_matches::<layout::Triangle>();
    baked_matches::<layout::Material>();
    baked_matches::<layout::WideNode>();
    baked_matches::<layout::Light>();
    // Negative control: a constructor written by position with two fields swapped (as the
    // old bake code could drift) evaluates to other bytes.
    let m = distinct::<layout::Material>();
    let swapped = m.literal().replacen(
        &format!("{}, {}", m.ior.literal(), m.ambient.literal()),
        &format!("{}, {}", m.ambient.literal(), m.ior.literal()),
        1,
    );
    assert_ne!(swapped, m.literal());
    assert_ne!(evaluated("Material", &swapped), rust_words(&m));
}

#[test]
fn every_shader_variant_parses_and_validates() {
    let keys = crate::common::keys::all_keys(&[1, 2, 65]);
    assert!(keys.len() > 40, "{}", keys.len());
    for key in keys {
        let src = shader::trace_source(&key, None);
        let module = parse(&src);
        validate(&module, &src);
        // The hardware traversal's variants alone bind a structure, and no BVH of their own.
        assert_eq!(
            src.contains("acceleration_structure;"),
            key.ray_query,
            "{key:?}"
        );
        assert!(!(key.ray_query && src.contains("bvh_wide")), "{key:?}");
        // Code for a missing primitive kind is left out, bindings and snippet too.
        for k in Primitive::ALL {
            let binding = format!("var<storage, read> {}", k.buffer());
            let snippet = format!("fn {}_hit(", k.name());
            assert_eq!(src.contains(&binding), key.has(k), "{key:?}");
            assert_eq!(src.contains(&snippet), key.has(k), "{key:?}");
        }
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
            kinds: ShaderKey::default()
                .with(Primitive::Sphere, true)
                .with(Primitive::Triangle, true)
                .kinds,
            smooth: false,
            instances: false,
            lights: true,
            secondary: true,
            refractive: true,
            fresnel: false,
            checker: false,
            stack_size: 1,
            naive_sphere: false,
            fixed_offset: None,
            baked: None,
            bvh: None,
            tree_only: false,
            resumable: false,
            restart: false,
            one_query: false,
            ray_query: false,
            points: false,
        }
    );
    // Adaptive supersampling: the variant that traces points.
    cornell.render.adaptive = 1.0 / 64.0;
    assert!(ShaderKey::for_scene(&layout::pack(&cornell).unwrap()).points);
    cornell.render.adaptive = 0.0;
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
    // Instances: the key says so, with a tree, and Auto never bakes them.
    let shelf = whitted::Scene::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/scenes/instances/shelf.toml"
    ))
    .unwrap();
    let p = layout::pack(&shelf).unwrap();
    let key = ShaderKey::for_scene(&p);
    assert!(key.instances && key.bvh.is_some() && key.smooth, "{key:?}");
    assert_eq!(p.instances.len(), 8);
    assert_eq!(ShaderKey::choose(&p, whitted::gpu::ShaderChoice::Auto), key);
}

/// Vertex normals are packed only for a scene with smooth triangles (12 bytes a triangle
/// beside its 48), one entry per triangle in the triangles' order, also through the BVH's
/// reordering: a flat triangle's entry is its own normal three times.
#[test]
fn vertex_normals_are_packed_only_when_some_triangle_is_smooth() {
    use whitted::MeshTransform;
    assert_eq!(std::mem::size_of::<layout::SmoothNormals>(), 12);
    let mut s = whitted::bench::mesh_scene(500, 8, 8);
    let flat = layout::pack(&s).unwrap();
    assert!(flat.smooth.is_empty());
    assert!(!ShaderKey::for_scene(&flat).smooth);
    let ball = whitted::mesh::icosphere(2);
    let white = s.objects[0].material;
    s.add_smooth_mesh(
        &ball,
        &ball,
        MeshTransform::new(0.3, DVec3::new(0.0, 0.5, 0.0)),
        white,
    )
    .unwrap();
    let p = layout::pack(&s).unwrap();
    assert!(!p.nodes.is_empty(), "through a BVH");
    assert!(ShaderKey::for_scene(&p).smooth);
    assert_eq!(p.smooth.len(), p.triangles.len());
    let (mut smooth, mut flat) = (0, 0);
    for (t, n) in p.triangles.iter().zip(&p.smooth) {
        if [n.n0, n.n1, n.n2] == [t.normal_oct; 3] {
            flat += 1;
        } else {
            // A smooth one: its vertex normals point away from the ball's centre, as its
            // corners do (normals follow their triangle through the reordering).
            smooth += 1;
            let centre = DVec3::new(0.0, 0.5, 0.0) - whitted::rules::origin(&s);
            let corner = DVec3::from_array(t.v0.map(f64::from)) - centre;
            let n0 = layout::decode_normal(n.n0);
            assert!(n0.dot(corner.normalize()) > 0.999, "{n0} at {corner}");
        }
    }
    assert_eq!(smooth, ball.len());
    assert!(flat > 0);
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
fn packing_is_placed_in_f64() {
    let s = whitted::Scene::builtin("cornell").unwrap();
    let near = layout::pack(&s).unwrap();
    let far = layout::pack(&s.translated(whitted::glam::DVec3::splat(1e5))).unwrap();
    // The origin moves with the scene, by exactly 1e5 (it is snapped to a grid of 2^-8 of the
    // scene's size); moving by 1e5 and back in f64 changes a coordinate by about 1e-11, far
    // below what f32 resolves, so the placed f32 data are identical.
    assert_eq!(
        whitted::rules::origin(&s.translated(DVec3::splat(1e5))),
        DVec3::splat(1e5)
    );
    assert_eq!(near, far);
}

#[test]
fn a_camera_move_changes_only_the_uniform_data() {
    let s = whitted::Scene::builtin("cornell").unwrap();
    let mut moved = s.clone();
    moved.camera.position += DVec3::new(0.3, -0.2, 0.7);
    moved.camera.look_at += DVec3::new(0.1, 0.0, 0.0);
    moved.camera.fov = 35.0;
    let (a, b) = (layout::pack(&s).unwrap(), layout::pack(&moved).unwrap());
    // Everything a baked shader is made of is the same, so is its key (and its pipeline).
    assert_eq!(
        (&a.spheres, &a.planes, &a.triangles),
        (&b.spheres, &b.planes, &b.triangles)
    );
    assert_eq!(
        (&a.lights, &a.materials, &a.wide),
        (&b.lights, &b.materials, &b.wide)
    );
    let key = |p| ShaderKey::choose(p, ShaderChoice::Baked);
    assert_eq!(key(&a), key(&b));
    assert_eq!(
        shader::trace_source(&key(&a), Some(&a)),
        shader::trace_source(&key(&b), Some(&b))
    );
    // Control: the camera itself is in the uniform data, and a moved sphere is another key.
    assert_ne!(a.params.eye, b.params.eye);
    let mut sphere = s.clone();
    if let whitted::Shape::Sphere { center, .. } = &mut sphere.objects.last_mut().unwrap().shape {
        center.y += 0.25;
    }
    let c = layout::pack(&sphere).unwrap();
    assert_ne!(key(&a), key(&c));
}

#[test]
fn baked_and_generic_shaders_validate_for_every_test_scene() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/scenes");
    let mut scenes: Vec<_> = whitted::scene::BUILTIN_NAMES
        .iter()
        .map(|name| whitted::Scene::builtin(name).unwrap())
        .collect();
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
                !baked && key.has(Primitive::Triangle)
            );
            // A kind left without its flat loop has nothing there to test.
            for k in Primitive::ALL {
                if key.has(k) && !key.flat_loop(k) {
                    assert_eq!(k.flat_count(&p), 0, "{k:?} in {:?}", key);
                }
            }
        }
    }
}

fn scene(name: &str) -> whitted::Scene {
    let path = format!("{}/tests/scenes/{name}", env!("CARGO_MANIFEST_DIR"));
    whitted::Scene::load(&path).unwrap()
}

/// A scene whose tree holds its spheres and triangles compiles no flat loop for them: the
/// packer counts none of them for the flat loops, so those loops would be dead code that the
/// driver compiles all the same. A plane keeps its loop beside the tree.
#[test]
fn a_tree_leaves_flat_loops_only_to_what_it_does_not_hold() {
    let flat_loops = |src: &str| {
        ["spheres", "planes", "triangles"].map(|b| src.contains(&format!("fn query_{b}(")))
    };
    let glass = scene("flat_glass.toml");
    let p = layout::pack(&glass).unwrap();
    let key = ShaderKey::for_scene(&p);
    assert!(key.tree_only && key.bvh.is_some(), "{key:?}");
    assert_eq!((p.params.n_spheres, p.params.n_triangles), (0, 0));
    assert_eq!(
        flat_loops(&shader::trace_source(&key, Some(&p))),
        [false; 3]
    );
    // Negative control: the same variant with the loops kept has them.
    let kept = ShaderKey {
        tree_only: false,
        ..key
    };
    assert_eq!(
        flat_loops(&shader::trace_source(&kept, Some(&p))),
        [true, false, true]
    );
    // The generic variant of a scene without a tree keeps them: it traverses an empty tree.
    let cornell = layout::pack(&whitted::Scene::builtin("cornell").unwrap()).unwrap();
    let generic = ShaderKey::choose(&cornell, whitted::gpu::ShaderChoice::Generic);
    assert!(generic.bvh.is_some() && !generic.tree_only);
    assert_eq!(
        flat_loops(&shader::trace_source(&generic, Some(&cornell))),
        [true; 3]
    );
    // Planes beside a tree (and an instance): their loop alone.
    let tetra = scene("differential/mirror_tetra.toml");
    let p = layout::pack(&tetra).unwrap();
    let key = ShaderKey::for_scene(&p);
    assert!(key.tree_only && key.has(Primitive::Plane), "{key:?}");
    assert_eq!(
        flat_loops(&shader::trace_source(&key, Some(&p))),
        [false, true, false]
    );
    // The hardware traversal's packing has the tree's order too.
    let p = layout::pack_tree(&glass, true).unwrap();
    let rq = ShaderKey::for_scene(&p).with_ray_query();
    assert!(rq.tree_only && rq.tree());
    assert_eq!(flat_loops(&shader::trace_source(&rq, Some(&p))), [false; 3]);
}

/// The BVH's stack is sized by bucket (a power of two at least what the tree needs), so that
/// scenes of the same kinds whose trees differ a little compose one shader, which the driver's
/// disk cache then serves to the second. The pending rays' stack is exactly max_depth + 1: the
/// resumable variant copies it whole, and a bucket of 64 for max_depth 40 more than doubled
/// its compile on Mesa 22.3.
#[test]
fn the_bvh_stack_comes_in_buckets_so_similar_trees_share_a_shader() {
    for name in [
        "flat_glass.toml",
        "smooth_glass.toml",
        "instances/shelf.toml",
    ] {
        let p = layout::pack(&scene(name)).unwrap();
        let need = 3 * p.wide_depth + 1;
        let got = ShaderKey::for_scene(&p).bvh.unwrap();
        assert!(
            got.is_power_of_two() && got >= need && got < 2 * need,
            "{name}: {got} for {need}"
        );
    }
    let mut fresnel = scene("parity/fresnel.toml");
    for depth in [4, 40, whitted::scene::limits::MAX_DEPTH] {
        fresnel.render.max_depth = depth;
        let key = ShaderKey::for_scene(&layout::pack(&fresnel).unwrap());
        assert_eq!(key.stack_size, depth + 1);
    }
}
