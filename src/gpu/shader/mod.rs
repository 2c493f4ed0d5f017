//! Composing the WGSL source for a scene: the shared pieces of `shaders/` joined in order, the
//! code for primitive kinds and materials the scene lacks left out (`//#if NAME` ... `//#else`
//! ... `//#endif` lines), and the bounce stack sized by a constant. A scene pays only for what
//! it contains, and pipelines are cached by the [`ShaderKey`].

mod kinds;

pub use super::key::{BAKE_LIMIT, MAX_BAKED, ShaderChoice, ShaderKey, bakeable};
use crate::gpu::layout::Packed;
use crate::gpu::primitive::Primitive;

const TYPES: &str = include_str!("../../../shaders/types.wgsl");
const BINDINGS: &str = include_str!("../../../shaders/bindings.wgsl");
const RNG: &str = include_str!("../../../shaders/rng.wgsl");
const PRIMITIVES: &str = include_str!("../../../shaders/primitives.wgsl");
const TIES: &str = include_str!("../../../shaders/ties.wgsl");
const INTERSECT: &str = include_str!("../../../shaders/intersect.wgsl");
const REFS: &str = include_str!("../../../shaders/refs.wgsl");
const INSTANCES: &str = include_str!("../../../shaders/instances.wgsl");
const BVH: &str = include_str!("../../../shaders/bvh.wgsl");
const RAY_QUERY: &str = include_str!("../../../shaders/ray_query.wgsl");
const SMOOTH: &str = include_str!("../../../shaders/smooth.wgsl");
const SHADE: &str = include_str!("../../../shaders/shade.wgsl");
const PENDING: &str = include_str!("../../../shaders/pending.wgsl");
const HIT: &str = include_str!("../../../shaders/hit.wgsl");
const RESUME: &str = include_str!("../../../shaders/resume.wgsl");
const TRACE: &str = include_str!("../../../shaders/trace.wgsl");
const SAMPLES: &str = include_str!("../../../shaders/samples.wgsl");

/// The trace shader's source for `key`; a baked key needs the packed scene it was made for.
/// Panics on a defect of the shader files' directives, which the unit tests rule out for
/// every key ([`compose_trace`] returns it as an error).
pub fn trace_source(key: &ShaderKey, scene: Option<&Packed>) -> String {
    compose_trace(key, scene)
        .unwrap_or_else(|e| panic!("{e}"))
        .source
}

/// A composed shader: its source, and for each of its lines the file and line it came from,
/// so that an error naga finds in it can be reported where it was written.
#[derive(Clone, Debug, Default)]
pub struct Composed {
    /// The WGSL source.
    pub source: String,
    /// For line i + 1 of `source`: the shader file (or `composed` for the host's constants
    /// and `baked` for the baked code) and its 1-based line there.
    pub origins: Vec<(&'static str, u32)>,
}

impl Composed {
    fn push_line(&mut self, line: &str, origin: (&'static str, u32)) {
        self.source.push_str(line);
        self.source.push('\n');
        self.origins.push(origin);
    }

    fn push_text(&mut self, text: &str, file: &'static str) {
        for (i, line) in text.lines().enumerate() {
            self.push_line(line, (file, i as u32 + 1));
        }
    }

    /// `file:line` of line `line` (1-based) of the composed source.
    pub fn origin(&self, line: usize) -> Option<String> {
        let (file, l) = self.origins.get(line.checked_sub(1)?)?;
        Some(format!("{file}:{l}"))
    }
}

/// [`trace_source`] with the origin of every line; an error names the shader file and line
/// of a malformed directive.
pub fn compose_trace(key: &ShaderKey, scene: Option<&Packed>) -> Result<Composed, String> {
    let mut c = Composed::default();
    // An enable directive comes before every declaration.
    let enable = if key.ray_query {
        "enable wgpu_ray_query;\n"
    } else {
        ""
    };
    let mut head = format!(
        "{enable}// Composed by whitted for {key:?}\nconst STACK_SIZE: u32 = {}u;\n",
        key.stack_size
    );
    head.push_str(&format!(
        "const WG_X: u32 = {}u;\nconst WG_Y: u32 = {}u;\n",
        super::WORKGROUP[0],
        super::WORKGROUP[1]
    ));
    let (step, light) = super::budget::weights(key);
    head.push_str(&format!(
        "const BVH_STACK: u32 = {}u;\nconst STEP_WEIGHT: u32 = {step}u;\nconst LIGHT_WEIGHT: u32 = {light}u;\n",
        super::budget::bvh_stack(key)
    ));
    if let Some(bits) = key.fixed_offset {
        head.push_str(&format!(
            "const FIXED_OFFSET_DISTANCE: f32 = {:e};\n",
            f32::from_bits(bits)
        ));
    }
    c.push_text(&head, "composed");
    let inserts = inserts(key, scene);
    let flags = key.flags();
    // Each kind's snippet where the variant has the kind, after the shared tests it uses.
    let snippets = Primitive::ALL
        .into_iter()
        .filter(|&k| key.has(k))
        .map(|k| k.snippet());
    for (file, part) in PARTS
        .into_iter()
        .take(4)
        .chain(snippets)
        .chain(PARTS.into_iter().skip(4))
    {
        preprocess(&mut c, file, part, &flags, &inserts)?;
    }
    Ok(c)
}

/// What the host writes into the trace shader for `key`, at each `//#insert NAME`.
fn inserts(key: &ShaderKey, scene: Option<&Packed>) -> Vec<Insert> {
    let baked = match (key.baked, scene) {
        (Some(_), Some(p)) => super::bake::code(p),
        _ => String::new(),
    };
    vec![
        Insert {
            name: "structs",
            text: super::layout::wgsl(),
            origin: "structs generated from src/gpu/layout/structs.rs",
        },
        Insert {
            name: "bindings",
            text: super::bindings::declarations(key),
            origin: "bindings generated from src/gpu/bindings.rs",
        },
        Insert {
            name: "state",
            text: super::state::declarations(&key.flags()),
            origin: "state generated from src/gpu/state.rs",
        },
        Insert {
            name: "baked",
            text: baked,
            origin: "baked",
        },
        Insert {
            name: "kinds",
            text: kinds::constants(),
            origin: "kinds generated from src/gpu/primitive.rs",
        },
        Insert {
            name: "flat",
            text: kinds::flat_loops(key),
            origin: "flat loops generated by src/gpu/shader/kinds.rs",
        },
        Insert {
            name: "surfaces",
            text: kinds::surfaces(key),
            origin: "surfaces generated by src/gpu/shader/kinds.rs",
        },
        Insert {
            name: "refs",
            text: kinds::refs(key),
            origin: "references generated by src/gpu/shader/kinds.rs",
        },
    ]
}

/// Where naga finds the first error in `c`, as `shaders/FILE.wgsl:LINE:COLUMN: message` of
/// the file the line came from; None if naga finds none (the driver refused it).
pub fn locate_error(c: &Composed) -> Option<String> {
    let at = |loc: naga::SourceLocation, message: String| {
        let origin = c.origin(loc.line_number as usize)?;
        Some(format!("{origin}:{}: {message}", loc.line_position))
    };
    let module = match naga::front::wgsl::parse_str(&c.source) {
        Ok(m) => m,
        Err(e) => return at(e.location(&c.source)?, e.message().to_string()),
    };
    let mut validator = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    );
    let e = validator.validate(&module).err()?;
    let (span, _) = e.spans().next()?;
    at(span.location(&c.source), e.as_inner().to_string())
}

/// Code the host writes into a shader at a `//#insert NAME` line.
struct Insert {
    name: &'static str,
    text: String,
    /// What its lines are reported as coming from.
    origin: &'static str,
}

/// The shader files of the trace shader, in order (each declaration may come before or after
/// its uses: WGSL's module scope has no order), with their paths for messages.
const PARTS: [(&str, &str); 16] = [
    ("shaders/types.wgsl", TYPES),
    ("shaders/bindings.wgsl", BINDINGS),
    ("shaders/rng.wgsl", RNG),
    ("shaders/primitives.wgsl", PRIMITIVES),
    ("shaders/ties.wgsl", TIES),
    ("shaders/intersect.wgsl", INTERSECT),
    ("shaders/refs.wgsl", REFS),
    ("shaders/instances.wgsl", INSTANCES),
    ("shaders/bvh.wgsl", BVH),
    ("shaders/ray_query.wgsl", RAY_QUERY),
    ("shaders/smooth.wgsl", SMOOTH),
    ("shaders/shade.wgsl", SHADE),
    ("shaders/pending.wgsl", PENDING),
    ("shaders/hit.wgsl", HIT),
    ("shaders/resume.wgsl", RESUME),
    ("shaders/trace.wgsl", TRACE),
];

/// The source of the sample-position entry point (rng.wgsl and its own bindings).
pub fn samples_source() -> String {
    format!("{RNG}\n{SAMPLES}")
}

/// Appends `src` (the file `file`) to `out`, keeping or dropping the lines between `//#if
/// NAME`, `//#else` and `//#endif` (nestable) by `flags`, and putting the text of an insert
/// in place of a kept `//#insert NAME` line. Strict: a name that is not a flag, an `//#else` or `//#endif`
/// without its `//#if`, a second `//#else`, an `//#if` left open and any other `//#` line are
/// errors naming the file and line.
fn preprocess(
    out: &mut Composed,
    file: &'static str,
    src: &str,
    flags: &[(&str, bool)],
    inserts: &[Insert],
) -> Result<(), String> {
    struct Block {
        cond: bool,
        outer: bool,
        line: usize,
        seen_else: bool,
    }
    let mut stack: Vec<Block> = Vec::new();
    let mut keep = true;
    for (i, line) in src.lines().enumerate() {
        let n = i + 1;
        let at = |what: String| format!("{file}:{n}: {what}");
        let t = line.trim();
        let Some(directive) = t.strip_prefix("//#") else {
            if keep {
                out.push_line(line, (file, n as u32));
            }
            continue;
        };
        let mut words = directive.split_whitespace();
        match (words.next(), words.next(), words.next()) {
            (Some("if"), Some(name), None) => {
                let Some(&(_, cond)) = flags.iter().find(|(f, _)| *f == name) else {
                    let known: Vec<&str> = flags.iter().map(|(f, _)| *f).collect();
                    return Err(at(format!(
                        "unknown flag `{name}` in `//#if` (known: {})",
                        known.join(", ")
                    )));
                };
                stack.push(Block {
                    cond,
                    outer: keep,
                    line: n,
                    seen_else: false,
                });
                keep = keep && cond;
            }
            (Some("else"), None, None) => {
                let Some(b) = stack.last_mut() else {
                    return Err(at("`//#else` without an open `//#if`".into()));
                };
                if b.seen_else {
                    return Err(at(format!(
                        "a second `//#else` for the `//#if` of line {}",
                        b.line
                    )));
                }
                b.seen_else = true;
                keep = b.outer && !b.cond;
            }
            (Some("endif"), None, None) => {
                let Some(b) = stack.pop() else {
                    return Err(at("`//#endif` without an open `//#if`".into()));
                };
                keep = b.outer;
            }
            (Some("insert"), Some(name), None) if inserts.iter().any(|i| i.name == name) => {
                let insert = inserts.iter().find(|i| i.name == name);
                if let Some(insert) = insert.filter(|_| keep) {
                    for (j, l) in insert.text.lines().enumerate() {
                        out.push_line(l, (insert.origin, j as u32 + 1));
                    }
                }
            }
            _ => return Err(at(format!("unknown directive `{t}`"))),
        }
    }
    if let Some(b) = stack.last() {
        return Err(format!("{file}:{}: `//#if` without its `//#endif`", b.line));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(src: &str, flags: &[(&str, bool)]) -> Result<String, String> {
        let mut c = Composed::default();
        let baked = [Insert {
            name: "baked",
            text: "BAKED CODE\n".into(),
            origin: "baked",
        }];
        preprocess(&mut c, "t.wgsl", src, flags, &baked).map(|()| c.source)
    }

    #[test]
    fn preprocess_keeps_the_taken_branches() {
        let src = "a\n//#if X\nb\n//#if Y\nc\n//#else\nd\n//#endif\n//#else\ne\n//#endif\nf\n";
        let ok = |x, y| run(src, &[("X", x), ("Y", y)]).unwrap();
        assert_eq!(ok(true, false), "a\nb\nd\nf\n");
        assert_eq!(ok(true, true), "a\nb\nc\nf\n");
        assert_eq!(ok(false, true), "a\ne\nf\n");
    }

    #[test]
    fn preprocess_refuses_what_it_does_not_know() {
        let flags = [("X", true)];
        let cases = [
            ("//#if Y\n//#endif\n", "t.wgsl:1: unknown flag `Y`"),
            ("a\n//#else\n", "t.wgsl:2: `//#else` without"),
            ("//#endif\n", "t.wgsl:1: `//#endif` without"),
            (
                "//#if X\n//#else\n//#else\n//#endif\n",
                "t.wgsl:3: a second `//#else`",
            ),
            ("//#if X\na\n", "t.wgsl:1: `//#if` without its `//#endif`"),
            ("//#elif X\n", "t.wgsl:1: unknown directive"),
            ("//#if X Y\n//#endif\n", "t.wgsl:1: unknown directive"),
            ("//#insert other\n", "t.wgsl:1: unknown directive"),
        ];
        for (src, want) in cases {
            let e = run(src, &flags).unwrap_err();
            assert!(e.starts_with(want), "{src:?}: {e}");
        }
    }

    #[test]
    fn baked_code_goes_in_at_its_marker_only_when_kept() {
        let src = "a\n//#if X\n//#insert baked\n//#endif\nb\n";
        assert_eq!(run(src, &[("X", true)]).unwrap(), "a\nBAKED CODE\nb\n");
        assert_eq!(run(src, &[("X", false)]).unwrap(), "a\nb\n");
    }

    /// The key of no primitive kind and no material feature.
    fn bare_key() -> ShaderKey {
        ShaderKey {
            stack_size: 1,
            ..ShaderKey::default()
        }
    }

    /// (Every key composes with an origin for each line: tests/shader_structure.rs.)
    #[test]
    fn a_line_knows_its_origin() {
        let key = bare_key();
        let c = compose_trace(&key, None).unwrap();
        let line = c
            .source
            .lines()
            .position(|l| l.starts_with("fn query("))
            .expect("query")
            + 1;
        let origin = c.origin(line).unwrap();
        assert!(origin.starts_with("shaders/intersect.wgsl:"), "{origin}");
        let (_, n) = origin.split_once(':').unwrap();
        let n: usize = n.parse().unwrap();
        assert!(
            INTERSECT
                .lines()
                .nth(n - 1)
                .unwrap()
                .starts_with("fn query(")
        );
    }

    #[test]
    fn a_naga_error_is_reported_where_it_was_written() {
        let key = bare_key();
        let mut c = compose_trace(&key, None).unwrap();
        // Break one line of trace.wgsl in the composed source: the report names that file
        // and line, not the line of the joined string.
        let line = c
            .source
            .lines()
            .zip(&c.origins)
            .position(|(l, (f, _))| {
                *f == "shaders/trace.wgsl" && l.trim_end().ends_with(';') && !l.contains("//")
            })
            .expect("a statement of trace.wgsl")
            + 1;
        let (_, n) = c.origins[line - 1];
        let mut lines: Vec<String> = c.source.lines().map(String::from).collect();
        lines[line - 1].push_str(" @@@ not wgsl");
        c.source = lines.join("\n") + "\n";
        let e = locate_error(&c).expect("a located error");
        assert!(e.starts_with(&format!("shaders/trace.wgsl:{n}:")), "{e}");
        assert!(line != n as usize, "the composed and original lines differ");
    }
}
