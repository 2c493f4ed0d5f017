//! The structure of every trace shader variant, read from naga's IR: each loop pays its
//! weight to the loop budget (src/gpu/budget.rs), and no variant nests control flow anywhere
//! near llvmpipe's limit of 80 levels, baked scenes with hundreds of lights, materials and
//! primitives included. No GPU needed; each check has a negative control.

use naga::{Block, Expression, Function, Handle, Literal, Module, Statement};
use whitted::gpu::{ShaderChoice, ShaderKey, budget, shader};

fn parse(src: &str) -> Module {
    naga::front::wgsl::parse_str(src).unwrap_or_else(|e| panic!("{}", e.emit_to_string(src)))
}

/// One loop statement of the entry point, calls followed.
#[derive(Debug)]
struct LoopInfo {
    /// The function whose body holds it.
    function: String,
    /// What the loop body pays at its top level: the constant part of `charge(w)`.
    weight: Option<u32>,
    /// Loop statements inside its body, at any depth, through calls.
    nested: u32,
    /// Not inside any other loop of the entry point.
    top_level: bool,
    /// The loop it is in (an index into the walk's loops).
    parent: Option<usize>,
    /// Its top-level charge has a part only known at run time (`2u + n.count`).
    dynamic: bool,
}

/// A call of `charge` whose weight is only known at run time (a prepaid static bound).
#[derive(Debug)]
struct Prepaid {
    /// The function it is in.
    function: String,
    /// The loop it is in.
    in_loop: Option<usize>,
}

struct Walker<'a> {
    module: &'a Module,
    loops: Vec<LoopInfo>,
    prepaid: Vec<Prepaid>,
    /// The loop being walked.
    current: Option<usize>,
}

impl Walker<'_> {
    fn name(&self, f: Option<Handle<Function>>) -> String {
        match f {
            Some(h) => self.module.functions[h].name.clone().unwrap_or_default(),
            None => "main".into(),
        }
    }

    fn function(&self, f: Option<Handle<Function>>) -> &Function {
        match f {
            Some(h) => &self.module.functions[h],
            None => &self.module.entry_points[0].function,
        }
    }

    /// The constant value of an expression of `f`: a literal, a constant, or for `a + b` the
    /// constant part.
    fn constant(&self, f: &Function, e: Handle<Expression>) -> Option<u32> {
        match &f.expressions[e] {
            Expression::Literal(Literal::U32(v)) => Some(*v),
            Expression::Constant(c) => {
                match &self.module.global_expressions[self.module.constants[*c].init] {
                    Expression::Literal(Literal::U32(v)) => Some(*v),
                    _ => None,
                }
            }
            Expression::Binary {
                op: naga::BinaryOperator::Add,
                left,
                right,
            } => self.constant(f, *left).or_else(|| self.constant(f, *right)),
            _ => None,
        }
    }

    /// The weight a loop body pays at its top level (a `for` body is a block of its own), if
    /// it calls `charge`.
    fn weight(&self, func: Option<Handle<Function>>, body: &Block) -> Option<u32> {
        let f = self.function(func);
        body.iter().find_map(|s| match s {
            Statement::Call {
                function,
                arguments,
                ..
            } if self.module.functions[*function].name.as_deref() == Some("charge") => {
                arguments.first().and_then(|a| self.constant(f, *a))
            }
            Statement::Block(b) => self.weight(func, b),
            _ => None,
        })
    }

    /// Whether an expression of `f` has a part that is not a constant.
    fn is_dynamic(&self, f: &Function, e: Handle<Expression>) -> bool {
        match &f.expressions[e] {
            Expression::Literal(_) | Expression::Constant(_) => false,
            Expression::Binary { left, right, .. } => {
                self.is_dynamic(f, *left) || self.is_dynamic(f, *right)
            }
            _ => true,
        }
    }

    /// Walks `block` of `func`, recording its loops; returns the loops it holds (through calls).
    fn block(&mut self, func: Option<Handle<Function>>, block: &Block, in_loop: bool) -> u32 {
        let mut count = 0;
        for s in block.iter() {
            if let Statement::Call {
                function,
                arguments,
                ..
            } = s
                && self.module.functions[*function].name.as_deref() == Some("charge")
                && let Some(a) = arguments.first()
                && self.is_dynamic(self.function(func), *a)
            {
                self.prepaid.push(Prepaid {
                    function: self.name(func),
                    in_loop: self.current,
                });
            }
            count += match s {
                Statement::Block(b) => self.block(func, b, in_loop),
                Statement::If { accept, reject, .. } => {
                    self.block(func, accept, in_loop) + self.block(func, reject, in_loop)
                }
                Statement::Switch { cases, .. } => cases
                    .iter()
                    .map(|c| self.block(func, &c.body, in_loop))
                    .sum(),
                Statement::Loop {
                    body, continuing, ..
                } => {
                    let at = self.loops.len();
                    let dynamic = body.iter().any(|s| match s {
                        Statement::Call {
                            function,
                            arguments,
                            ..
                        } if self.module.functions[*function].name.as_deref() == Some("charge") => {
                            arguments
                                .first()
                                .is_some_and(|a| self.is_dynamic(self.function(func), *a))
                        }
                        _ => false,
                    });
                    self.loops.push(LoopInfo {
                        function: self.name(func),
                        weight: self.weight(func, body),
                        nested: 0,
                        top_level: !in_loop,
                        parent: self.current,
                        dynamic,
                    });
                    let outer = self.current.replace(at);
                    let nested = self.block(func, body, true) + self.block(func, continuing, true);
                    self.current = outer;
                    self.loops[at].nested = nested;
                    1 + nested
                }
                Statement::Call { function, .. } => {
                    let callee = &self.module.functions[*function];
                    self.block(Some(*function), &callee.body, in_loop)
                }
                _ => 0,
            };
        }
        count
    }
}

fn loops_of(src: &str) -> (Vec<LoopInfo>, Vec<Prepaid>) {
    let module = parse(src);
    let mut w = Walker {
        module: &module,
        loops: Vec::new(),
        prepaid: Vec::new(),
        current: None,
    };
    let body = module.entry_points[0].function.body.clone();
    w.block(None, &body, false);
    (w.loops, w.prepaid)
}

/// Loops whose trip count is paid for in advance by a static bound (and that hold no loop):
/// a BVH leaf's references (paid with its node, in bvh_query's loop) and the sample position's
/// cycle walk.
const PREPAID: [&str; 2] = ["visit_leaf", "cmj_permute"];
/// Loops outside every paid loop, counted in budget::slack.
const SLACK: [&str; 1] = ["cmj_grid"];

/// Checks the budget rule for a composed source; the first broken loop, if any.
fn check_charges(key: &ShaderKey, src: &str) -> Result<(), String> {
    let (loops, prepaid) = loops_of(src);
    let (step, light) = budget::weights(key);
    let mut step_loops = 0;
    for l in &loops {
        match l.weight {
            Some(w) if w < 1 + l.nested => {
                return Err(format!(
                    "a loop pays {w} but holds {} loops: {l:?}",
                    l.nested
                ));
            }
            Some(w) => {
                if l.top_level {
                    step_loops += 1;
                    if w != step || 1 + l.nested != step {
                        return Err(format!("the step loop pays {w}, STEP_WEIGHT {step}: {l:?}"));
                    }
                }
                if l.function == "shade_lights" && (w != light || 1 + l.nested != light) {
                    return Err(format!(
                        "the light loop pays {w}, LIGHT_WEIGHT {light}: {l:?}"
                    ));
                }
            }
            None if l.top_level && SLACK.contains(&l.function.as_str()) => {}
            None if PREPAID.contains(&l.function.as_str()) && l.nested == 0 => {
                // Paid in advance, by a charge with a run-time part: the node's (2u + n.count)
                // in the loop around a leaf, the sample cost in the step loop around a walk.
                let parent = l.parent.map(|p| &loops[p]);
                let paid = match l.function.as_str() {
                    "visit_leaf" => parent.is_some_and(|p| p.dynamic && p.function == "bvh_query"),
                    _ => prepaid
                        .iter()
                        .any(|c| c.function == "main" && c.in_loop == l.parent),
                };
                if !paid {
                    return Err(format!("a prepaid loop is not paid for: {l:?}"));
                }
            }
            None => return Err(format!("a loop pays nothing: {l:?}")),
        }
    }
    if step_loops != 1 {
        return Err(format!("{step_loops} paid loops at the top level"));
    }
    let slack_loops = loops
        .iter()
        .filter(|l| l.top_level && l.weight.is_none())
        .count();
    // Two for the grid, one for each stack loaded and saved.
    if slack_loops > 6 {
        return Err(format!("{slack_loops} unpaid top-level loops"));
    }
    Ok(())
}

#[test]
fn every_loop_of_every_variant_pays_its_weight() {
    let keys = crate::common::keys::all_keys(&[1, 2, 65]);
    for key in &keys {
        let src = shader::trace_source(key, None);
        check_charges(key, &src).unwrap_or_else(|e| panic!("{key:?}: {e}"));
    }
    // And the baked variant of a scene with lights (its queries have no loop).
    let scene = whitted::Scene::builtin("cornell").unwrap();
    let p = whitted::gpu::layout::pack(&scene).unwrap();
    let key = ShaderKey::choose(&p, ShaderChoice::Baked);
    check_charges(&key, &shader::trace_source(&key, Some(&p))).unwrap();
    let resumable = ShaderKey {
        resumable: true,
        ..key
    };
    check_charges(&resumable, &shader::trace_source(&resumable, Some(&p))).unwrap();
}

fn fullest_key() -> ShaderKey {
    crate::common::keys::all_keys(&[1, 65])
        .into_iter()
        .find(|k| {
            k.bvh.is_some()
                && k.has(whitted::gpu::primitive::Primitive::Sphere)
                && k.lights
                && k.resumable
        })
        .expect("a key with a BVH")
}

#[test]
fn the_charge_check_finds_an_underpaid_loop() {
    // Negative controls: the light loop paying 1 while a shadow query's loops run inside it,
    // and the step loop paying 1 while the queries' loops run inside it (with one query call
    // site too, where the light loop holds no loop and pays 1 by right).
    let key = fullest_key();
    assert!(!key.one_query);
    let one = ShaderKey {
        one_query: true,
        ..key
    };
    for (key, weight) in [
        (key, "LIGHT_WEIGHT"),
        (key, "STEP_WEIGHT"),
        (one, "STEP_WEIGHT"),
    ] {
        let src = shader::trace_source(&key, None);
        assert!(check_charges(&key, &src).is_ok());
        let under = src.replace(&format!("charge({weight})"), "charge(1u)");
        assert_ne!(under, src);
        let e = check_charges(&key, &under).unwrap_err();
        assert!(e.contains("pays 1"), "{weight}: {e}");
    }
}

#[test]
fn the_charge_check_finds_prepaid_loops_not_paid_for() {
    // Negative controls: a BVH node that no longer pays for its leaf's references, and a
    // sample position computed without paying for its cycle walks.
    let key = fullest_key();
    let src = shader::trace_source(&key, None);
    for (from, to) in [
        ("charge(2u + count)", "charge(2u)"),
        ("charge(sample_cost)", "!suspended"),
    ] {
        let unpaid = src.replace(from, to);
        assert_ne!(unpaid, src, "{from}");
        let e = check_charges(&key, &unpaid).unwrap_err();
        assert!(e.contains("not paid for"), "{from}: {e}");
    }
}

#[test]
fn the_charge_check_finds_a_loop_that_pays_nothing() {
    // Negative control: the sphere loop of a query (generated from the kind table) without
    // its charge.
    let key = fullest_key();
    let src = shader::trace_source(&key, None);
    let free = src.replace(
        "        if !charge(1u) {\n            return QUERY_SUSPENDED;\n        }\n        prims += 1u;\n        let i = st.q.cursor - before;\n        let r = spheres[i];",
        "        let i = st.q.cursor - before;\n        let r = spheres[i];",
    );
    assert_ne!(free, src);
    let e = check_charges(&key, &free).unwrap_err();
    assert!(e.contains("pays nothing"), "{e}");
}

/// The deepest nesting of control flow in the entry point, as a driver that inlines every
/// call sees it: each `if` and loop one level, a `switch` one level per case (drivers turn it
/// into a chain of nested `if`s), and the statements after one that may `return` one level
/// deeper (a driver lowers an early return into an `if` around the rest of the function).
fn nesting(module: &Module) -> u32 {
    fn block(m: &Module, b: &Block) -> (u32, bool) {
        let (mut deepest, mut extra, mut returns) = (0, 0, false);
        for s in b.iter() {
            let (d, r) = statement(m, s);
            deepest = deepest.max(d + extra);
            if r {
                extra += 1;
                returns = true;
            }
        }
        (deepest, returns)
    }
    fn statement(m: &Module, s: &Statement) -> (u32, bool) {
        match s {
            Statement::Block(b) => block(m, b),
            Statement::If { accept, reject, .. } => {
                let (a, ra) = block(m, accept);
                let (r, rr) = block(m, reject);
                (1 + a.max(r), ra || rr)
            }
            Statement::Switch { cases, .. } => {
                let mut deepest = 0;
                let mut returns = false;
                for c in cases {
                    let (d, r) = block(m, &c.body);
                    deepest = deepest.max(d);
                    returns |= r;
                }
                (cases.len() as u32 + deepest, returns)
            }
            Statement::Loop {
                body, continuing, ..
            } => {
                let (b, rb) = block(m, body);
                let (c, rc) = block(m, continuing);
                (1 + b.max(c), rb || rc)
            }
            Statement::Call { function, .. } => (block(m, &m.functions[*function].body).0, false),
            Statement::Return { .. } => (0, true),
            _ => (0, false),
        }
    }
    block(module, &module.entry_points[0].function.body).0
}

/// The most nesting any variant may have: llvmpipe ignores what lies beyond 80 levels
/// (LP_MAX_TGSI_NESTING), and the driver adds a few of its own (loop breaks).
const MAX_NESTING: u32 = 48;

#[test]
fn no_variant_nests_control_flow_near_llvmpipes_limit() {
    let mut deepest = 0;
    for key in crate::common::keys::all_keys(&[1, 65]) {
        let n = nesting(&parse(&shader::trace_source(&key, None)));
        assert!(n <= MAX_NESTING, "{key:?}: {n}");
        deepest = deepest.max(n);
    }
    // Baked scenes past every count the bake rule and the old switch statements were keyed
    // on: 200 lights, 200 materials, and the most primitives that `auto` bakes.
    use glam::DVec3;
    use whitted::{Light, Material, MaterialKind, Shape};
    let mut s = whitted::Scene::new();
    let mut mats = Vec::new();
    for i in 0..200 {
        mats.push(s.add_material(Material::new(
            &format!("m{i}"),
            if i % 3 == 0 {
                MaterialKind::Mirror
            } else {
                MaterialKind::Refractive {
                    ior: 1.5,
                    fresnel: true,
                }
            },
        )));
    }
    for i in 0..shader::BAKE_LIMIT {
        let x = i as f64 * 0.1;
        let shape = match i % 3 {
            0 => Shape::Sphere {
                center: DVec3::new(x, 0.0, -3.0),
                radius: 0.04,
            },
            1 => Shape::Plane {
                point: DVec3::new(0.0, -1.0 - x, 0.0),
                normal: DVec3::Y,
            },
            _ => Shape::Triangle {
                vertices: [
                    DVec3::new(x, 0.0, -4.0),
                    DVec3::new(x + 0.05, 0.0, -4.0),
                    DVec3::new(x, 0.05, -4.0),
                ],
            },
        };
        s.add_object(shape, mats[(i * 7) % 200]);
    }
    for i in 0..200 {
        s.add_light(Light::new(DVec3::new(i as f64 * 0.01, 2.0, 0.0)));
    }
    s.render.max_depth = 12;
    let p = whitted::gpu::layout::pack(&s).unwrap();
    for resumable in [false, true] {
        let key = ShaderKey {
            resumable,
            ..ShaderKey::choose(&p, ShaderChoice::Auto)
        };
        assert!(key.baked.is_some());
        let n = nesting(&parse(&shader::trace_source(&key, Some(&p))));
        eprintln!("baked, 200 lights, 200 materials, 64 primitives: nesting {n}");
        assert!(n <= MAX_NESTING, "baked: {n}");
        deepest = deepest.max(n);
    }
    eprintln!("deepest nesting of any variant: {deepest}");
}

#[test]
fn the_nesting_measure_sees_a_long_switch() {
    // Negative control: an 81-case switch, as the baked light_at used to be, measures past
    // llvmpipe's 80 levels.
    let cases: String = (0..81)
        .map(|i| format!("        case {i}u: {{ return {i}.0; }}\n"))
        .collect();
    let src = format!(
        "fn pick(i: u32) -> f32 {{\n    switch i {{\n{cases}        default: {{ return 0.0; }}\n    }}\n}}\n\
         @group(0) @binding(0) var<storage, read_write> out: array<f32>;\n\
         @compute @workgroup_size(1)\nfn main(@builtin(global_invocation_id) g: vec3<u32>) {{\n    out[g.x] = pick(g.x);\n}}\n"
    );
    let n = nesting(&parse(&src));
    assert!(n > 80, "{n}");
}

/// The uniform buffers a shader declares (naga's global variables in the uniform space).
fn uniform_buffers(module: &Module) -> Vec<String> {
    module
        .global_variables
        .iter()
        .filter(|(_, v)| v.space == naga::AddressSpace::Uniform)
        .map(|(_, v)| v.name.clone().unwrap_or_default())
        .collect()
}

#[test]
fn no_variant_reads_a_uniform_buffer() {
    // Mesa 22.3's lavapipe inlines a uniform buffer's values into the shader and compiles it
    // again at every dispatch (src/gpu/bindings.rs, Resource::Params): 0.6 s a dispatch of the
    // box with an empty driver cache. The dispatch's parameters are in a storage buffer.
    let scene = whitted::Scene::builtin("cornell").unwrap();
    let p = whitted::gpu::layout::pack(&scene).unwrap();
    let baked = ShaderKey::choose(&p, ShaderChoice::Baked);
    for key in crate::common::keys::all_keys(&[1, 2, 65]) {
        let found = uniform_buffers(&parse(&shader::trace_source(&key, None)));
        assert!(found.is_empty(), "{key:?} reads uniform buffers {found:?}");
    }
    let found = uniform_buffers(&parse(&shader::trace_source(&baked, Some(&p))));
    assert!(
        found.is_empty(),
        "the baked box reads uniform buffers {found:?}"
    );
}

#[test]
fn the_uniform_check_sees_a_uniform_buffer() {
    let src = shader::trace_source(&fullest_key(), None).replace(
        "var<storage, read> params: Params;",
        "var<uniform> params: Params;",
    );
    assert_eq!(uniform_buffers(&parse(&src)), vec!["params".to_string()]);
}

/// Every key composes, and every line of the composed source knows the shader file and line
/// it came from (what a naga error is reported at).
#[test]
fn every_key_composes_and_every_line_knows_its_origin() {
    for key in crate::common::keys::all_keys(&[1, 65]) {
        let c = shader::compose_trace(&key, None).unwrap();
        assert_eq!(c.source.lines().count(), c.origins.len(), "{key:?}");
    }
}
