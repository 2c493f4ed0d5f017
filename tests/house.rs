//! The house rules of the source tree (docs/architecture.md, "The module layout"), checked over
//! the files themselves so that they cannot drift:
//! - no cycles between modules: within each module, the graph of its children (an edge where
//!   code under one names a path under another) has no cycle, in the library and in the binary;
//! - no function in src/ or shaders/ over [`MAX_FUNCTION_LINES`] lines, no file over
//!   [`MAX_FILE_LINES`];
//! - the trace shader's state declared once (at most [`MAX_PRIVATE`] `var<private>` in
//!   shaders/), and no run of six lines repeated in shaders/;
//! - the `gpu` feature alone builds no bench, and the README holds no table of measurements.
//!
//! Each check has a negative control on a made-up tree or text, so that a parser that sees
//! nothing cannot pass.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The longest function, in lines from its `fn` to its closing brace.
const MAX_FUNCTION_LINES: usize = 80;
/// The longest source file, in lines.
const MAX_FILE_LINES: usize = 500;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every file under `dir` whose name ends with one of `exts`, sorted.
fn files(dir: &Path, exts: &[&str]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if exts.iter().any(|x| p.extension().is_some_and(|e| e == *x)) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// The text with comments and the contents of string and character literals blanked (lines
/// kept), so that braces, `fn` and paths are only counted in code.
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let rest = &text[i..];
        if rest.starts_with("//") {
            let end = rest.find('\n').map_or(b.len(), |n| i + n);
            i = end;
        } else if rest.starts_with("/*") {
            let end = rest.find("*/").map_or(b.len(), |n| i + n + 2);
            out.extend(text[i..end].chars().filter(|&c| c == '\n'));
            i = end;
        } else if let Some(end) = raw_string_end(rest) {
            out.push_str("\"\"");
            out.extend(rest[..end].chars().filter(|&c| c == '\n'));
            i += end;
        } else if b[i] == b'"' {
            let mut j = i + 1;
            while j < b.len() && b[j] != b'"' {
                j += if b[j] == b'\\' { 2 } else { 1 };
            }
            out.push_str("\"\"");
            out.extend(text[i..j.min(b.len())].chars().filter(|&c| c == '\n'));
            i = j + 1;
        } else if let Some(n) = char_literal(rest) {
            out.push_str("' '");
            i += n;
        } else {
            let c = rest.chars().next().unwrap();
            out.push(c);
            i += c.len_utf8();
        }
    }
    out
}

/// The length of a raw string literal (`r"…"`, `r#"…"#`) at the start of `s`.
fn raw_string_end(s: &str) -> Option<usize> {
    let after_r = s.strip_prefix('r')?;
    let hashes = after_r.len() - after_r.trim_start_matches('#').len();
    let body = after_r[hashes..].strip_prefix('"')?;
    let close = format!("\"{}", "#".repeat(hashes));
    Some(1 + hashes + 1 + body.find(&close)? + close.len())
}

/// The length of a character literal (`'x'`, `'\n'`, `'\''`) at the start of `s`; lifetimes
/// (`'a`) are not literals.
fn char_literal(s: &str) -> Option<usize> {
    let b = s.as_bytes();
    if b.first() != Some(&b'\'') {
        return None;
    }
    if b.get(1) == Some(&b'\\') {
        return s[2..].find('\'').map(|n| n + 3);
    }
    let c = s[1..].chars().next()?;
    (s[1 + c.len_utf8()..].starts_with('\'')).then_some(2 + c.len_utf8())
}

/// Functions (Rust or WGSL) longer than `max` lines in `text`: (name, first line, lines).
fn long_functions(text: &str, max: usize) -> Vec<(String, usize, usize)> {
    let code = code_only(text);
    let lines: Vec<&str> = code.lines().collect();
    let mut out = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        let Some(name) = fn_name(line) else { continue };
        let (mut depth, mut opened) = (0i64, false);
        for (j, l) in lines.iter().enumerate().skip(i) {
            for c in l.chars() {
                match c {
                    '{' => (depth, opened) = (depth + 1, true),
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            if !opened && l.trim_end().ends_with(';') {
                break; // a declaration without a body (a trait's)
            }
            if opened && depth <= 0 {
                if j - i + 1 > max {
                    out.push((name.to_string(), i + 1, j - i + 1));
                }
                break;
            }
        }
    }
    out
}

/// The name of the function a line starts, if it does: `fn NAME` after any qualifiers.
fn fn_name(line: &str) -> Option<&str> {
    let mut words = line.split_whitespace().peekable();
    while let Some(w) = words.next() {
        let q = w.starts_with("pub") || matches!(w, "const" | "async" | "unsafe" | "extern");
        if w == "fn" {
            let name = words.next()?;
            let end = name.find(|c: char| !(c.is_alphanumeric() || c == '_'))?;
            return Some(&name[..end]);
        }
        if !q && !w.starts_with('"') {
            return None;
        }
    }
    None
}

#[test]
fn no_function_over_80_lines_and_no_file_over_500() {
    let mut faults = Vec::new();
    for dir in ["src", "shaders"] {
        for f in files(&root().join(dir), &["rs", "wgsl"]) {
            let text = std::fs::read_to_string(&f).unwrap();
            let rel = f.strip_prefix(root()).unwrap().display().to_string();
            let n = text.lines().count();
            if n > MAX_FILE_LINES {
                faults.push(format!("{rel}: {n} lines (at most {MAX_FILE_LINES})"));
            }
            for (name, line, len) in long_functions(&text, MAX_FUNCTION_LINES) {
                faults.push(format!(
                    "{rel}:{line}: fn {name} is {len} lines (at most {MAX_FUNCTION_LINES})"
                ));
            }
        }
    }
    assert!(
        faults.is_empty(),
        "{} faults:\n{}",
        faults.len(),
        faults.join("\n")
    );
}

#[test]
fn the_length_check_sees_long_functions_and_skips_strings_and_comments() {
    let body = "    x += 1;\n".repeat(85);
    let text = format!(
        "// fn not_me() {{\nconst S: &str = \"}} fn nor_me() {{\";\npub(crate) fn long(x: &mut u32) {{\n{body}}}\nfn short() {{ let c = '}}'; }}\ntrait T {{ fn decl(&self); }}\nfn wgsl_like(p: ptr<function, u32>) -> u32 {{\n{body}    return 0u;\n}}\n"
    );
    let found: Vec<_> = long_functions(&text, MAX_FUNCTION_LINES)
        .into_iter()
        .map(|f| f.0)
        .collect();
    assert_eq!(found, ["long", "wgsl_like"]);
    assert!(
        long_functions("fn f() {\n}\n", 1)
            .iter()
            .any(|f| f.0 == "f" && f.2 == 2)
    );
}

/// A crate's modules, each a path of names (`["gpu", "bake"]`), with its source text.
fn modules(src: &Path, root_file: &str, skip: &[&str]) -> BTreeMap<Vec<String>, String> {
    let mut out = BTreeMap::new();
    for f in files(src, &["rs"]) {
        let rel = f.strip_prefix(src).unwrap().with_extension("");
        let mut path: Vec<String> = rel
            .iter()
            .map(|c| c.to_string_lossy().into_owned())
            .collect();
        let file = rel.to_string_lossy().into_owned();
        if file != root_file
            && (skip
                .iter()
                .any(|s| file == *s || file.starts_with(&format!("{s}/")))
                || ["lib", "main"].contains(&file.as_str()))
        {
            continue;
        }
        if file == root_file || path.last().is_some_and(|l| l == "mod") {
            path.pop();
            if file == root_file {
                path.clear();
            }
        }
        out.insert(path, code_only(&std::fs::read_to_string(&f).unwrap()));
    }
    out
}

/// The `use` trees of `code` expanded into paths (`use a::{b, c::d};` gives a::b and a::c::d),
/// and every other `crate::…`, `super::…` and `self::…` path it names.
fn named_paths(code: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(at) = find_word(rest, "use") {
        let tail = &rest[at + 3..];
        let end = tail.find(';').unwrap_or(tail.len());
        let tree: Vec<&str> = tail[..end].split_whitespace().collect();
        // `X as Y` names X: drop each `as` and the name after it, then the spaces.
        let mut kept = String::new();
        let mut words = tree.iter();
        while let Some(w) = words.next() {
            if *w == "as" {
                let renamed = words.next().copied().unwrap_or("");
                kept.push_str(
                    renamed.trim_start_matches(|c: char| c.is_alphanumeric() || c == '_'),
                );
            } else {
                kept.push_str(w);
            }
        }
        expand_use(&kept, &mut Vec::new(), &mut out);
        rest = &tail[end..];
    }
    for start in ["crate::", "super::", "self::"] {
        let mut from = 0;
        while let Some(n) = code[from..].find(start) {
            let at = from + n;
            let word_start =
                at == 0 || !code[..at].ends_with(|c: char| c.is_alphanumeric() || c == '_');
            let taken = code[at..]
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect::<String>();
            if word_start {
                out.push(
                    taken
                        .split("::")
                        .filter(|s| !s.is_empty())
                        .map(String::from)
                        .collect(),
                );
            }
            from = at + start.len();
        }
    }
    out
}

fn find_word(s: &str, word: &str) -> Option<usize> {
    let mut from = 0;
    while let Some(n) = s[from..].find(word) {
        let at = from + n;
        let before = at == 0 || !s[..at].ends_with(|c: char| c.is_alphanumeric() || c == '_');
        let after = !s[at + word.len()..].starts_with(|c: char| c.is_alphanumeric() || c == '_');
        if before && after {
            return Some(at);
        }
        from = at + word.len();
    }
    None
}

/// Expands one `use` tree (spaces removed) under `prefix` into `out`.
fn expand_use(tree: &str, prefix: &mut Vec<String>, out: &mut Vec<Vec<String>>) {
    let tree = tree.trim_start_matches("::");
    if let Some(open) = tree.find('{') {
        let head: Vec<String> = tree[..open]
            .split("::")
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect();
        let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
        let n = prefix.len();
        prefix.extend(head);
        let (mut depth, mut start) = (0, 0);
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    expand_use(&inner[start..i], prefix, out);
                    start = i + 1;
                }
                _ => {}
            }
        }
        expand_use(&inner[start..], prefix, out);
        prefix.truncate(n);
    } else if !tree.is_empty() {
        let mut p = prefix.clone();
        p.extend(
            tree.split("::")
                .filter(|s| !s.is_empty() && *s != "*")
                .map(String::from),
        );
        out.push(p);
    }
}

/// The module a path named in module `at` lands in: the longest prefix that is a module.
/// A name the crate root re-exports (`pub use crate::render::Region;` makes `crate::Region`
/// mean the render module) resolves to the module it comes from.
fn resolve(
    at: &[String],
    path: &[String],
    known: &BTreeSet<Vec<String>>,
    aliases: &BTreeMap<String, Vec<String>>,
) -> Option<Vec<String>> {
    if let [first, name, ..] = path
        && first == "crate"
        && let Some(m) = aliases.get(name)
    {
        return Some(m.clone());
    }
    let mut base: Vec<String> = at.to_vec();
    let mut rest = path;
    match path.first().map(String::as_str) {
        Some("crate") => (base.clear(), rest = &path[1..]).1,
        Some("self") => rest = &path[1..],
        Some("super") => {
            while rest.first().is_some_and(|s| s == "super") {
                base.pop();
                rest = &rest[1..];
            }
        }
        // A bare first name: a child module of `at` (`use layout::pack;` in gpu/mod.rs).
        Some(_) => {}
        None => return None,
    }
    let mut best = None;
    let mut cur = base.clone();
    if known.contains(&cur)
        && path
            .first()
            .is_some_and(|s| s == "crate" || s == "super" || s == "self")
    {
        best = Some(cur.clone());
    }
    for name in rest {
        cur.push(name.clone());
        if known.contains(&cur) {
            best = Some(cur.clone());
        } else {
            break;
        }
    }
    best
}

/// The cycles among the children of each module: for every named path from module A into
/// module B, an edge between the children of their deepest common ancestor that hold them
/// (none where one holds the other). Returns each strongly connected set of two or more.
fn cycles(mods: &BTreeMap<Vec<String>, String>) -> Vec<Vec<String>> {
    strongly_connected(&edges(mods).keys().cloned().collect())
}

/// The edges between siblings, each with the first module and path that makes it
/// (`gpu::bake names crate::gpu::plan::Resume`), for the failure message.
fn edges(mods: &BTreeMap<Vec<String>, String>) -> BTreeMap<(Vec<String>, Vec<String>), String> {
    let known: BTreeSet<Vec<String>> = mods.keys().cloned().collect();
    let mut aliases = BTreeMap::new();
    for p in named_paths(mods.get(&Vec::new()).map_or("", String::as_str)) {
        let (Some(name), Some(to)) = (p.last(), resolve(&[], &p, &known, &BTreeMap::new())) else {
            continue;
        };
        if !known.contains(&vec![name.clone()]) && !to.is_empty() {
            aliases.insert(name.clone(), to);
        }
    }
    let mut edges = BTreeMap::new();
    for (at, code) in mods {
        for p in named_paths(code) {
            let Some(to) = resolve(at, &p, &known, &aliases) else {
                continue;
            };
            let common = at.iter().zip(&to).take_while(|(a, b)| a == b).count();
            if common < at.len() && common < to.len() {
                let why = format!("{} names {}", at.join("::"), p.join("::"));
                edges
                    .entry((at[..=common].to_vec(), to[..=common].to_vec()))
                    .or_insert(why);
            }
        }
    }
    edges
}

/// The strongly connected components of the edge set (by reachability); those of more than one node, each sorted.
fn strongly_connected(edges: &BTreeSet<(Vec<String>, Vec<String>)>) -> Vec<Vec<String>> {
    let nodes: BTreeSet<&Vec<String>> = edges.iter().flat_map(|(a, b)| [a, b]).collect();
    let nodes: Vec<&Vec<String>> = nodes.into_iter().collect();
    let index_of = |n: &Vec<String>| nodes.iter().position(|m| *m == n).unwrap();
    let adj: Vec<Vec<usize>> = nodes
        .iter()
        .map(|n| {
            edges
                .iter()
                .filter(|(a, _)| a == *n)
                .map(|(_, b)| index_of(b))
                .collect()
        })
        .collect();
    // Reachability closure (the graphs are tens of nodes): i and j share a component when
    // each reaches the other.
    let reach: Vec<BTreeSet<usize>> = (0..nodes.len())
        .map(|s| {
            let (mut seen, mut stack) = (BTreeSet::new(), vec![s]);
            while let Some(v) = stack.pop() {
                for &w in &adj[v] {
                    if seen.insert(w) {
                        stack.push(w);
                    }
                }
            }
            seen
        })
        .collect();
    let mut done = BTreeSet::new();
    let mut out = Vec::new();
    for i in 0..nodes.len() {
        if done.contains(&i) || !reach[i].contains(&i) {
            continue;
        }
        let comp: Vec<usize> = (0..nodes.len())
            .filter(|&j| reach[i].contains(&j) && reach[j].contains(&i))
            .collect();
        done.extend(comp.iter().copied());
        out.push(comp.iter().map(|&j| nodes[j].join("::")).collect());
    }
    out
}

#[test]
fn no_module_cycles() {
    let src = root().join("src");
    let lib = modules(&src, "lib", &["cli"]);
    let bin = modules(&src, "main", &[]);
    let bin: BTreeMap<_, _> = bin
        .into_iter()
        .filter(|(k, _)| k.is_empty() || k[0] == "cli")
        .collect();
    assert!(
        lib.len() > 40 && lib.contains_key(&vec!["gpu".to_string(), "bake".to_string()]),
        "{:?}",
        lib.keys()
    );
    assert!(
        bin.keys().any(|k| k.len() == 1 && k[0] == "cli"),
        "{:?}",
        bin.keys()
    );
    let mut faults = Vec::new();
    for (krate, mods) in [("library", &lib), ("binary", &bin)] {
        let named = edges(mods);
        for c in cycles(mods) {
            let inside = named
                .iter()
                .filter(|((a, b), _)| c.contains(&a.join("::")) && c.contains(&b.join("::")))
                .map(|((a, b), why)| format!("  {} -> {} ({why})", a.join("::"), b.join("::")));
            let inside: Vec<String> = inside.collect();
            faults.push(format!(
                "{krate}: a cycle among {}:\n{}",
                c.join(", "),
                inside.join("\n")
            ));
        }
    }
    assert!(faults.is_empty(), "{}", faults.join("\n"));
}

#[test]
fn the_cycle_check_finds_a_made_up_cycle() {
    let m = |p: &str, code: &str| {
        let path = p
            .split("::")
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect::<Vec<_>>();
        (path, code_only(code))
    };
    let tree: BTreeMap<_, _> = [
        m("", "pub mod a; pub mod b; pub mod c;"),
        m("a", "use crate::b::{x::Y, Z as W};"),
        m("b", "pub mod x;"),
        m("b::x", "fn f() { super::super::c::g(); }"),
        // A comment and a string naming a are not uses of it.
        m(
            "c",
            "// use crate::a;\nconst S: &str = \"crate::a::T\";\nuse crate::{d, a::{self}};",
        ),
    ]
    .into_iter()
    .collect();
    assert_eq!(
        cycles(&tree),
        [vec!["a".to_string(), "b".to_string(), "c".to_string()]]
    );
    // Without the last edge there is none; parent and child naming each other is not one.
    let mut acyclic = tree.clone();
    acyclic.insert(vec!["c".into()], code_only("use crate::d; fn g() {}"));
    acyclic.insert(vec!["b".into()], code_only("pub mod x; use x::Y;"));
    acyclic.insert(
        vec!["b".into(), "x".into()],
        code_only("use super::*; fn f() { super::super::c::g(); }"),
    );
    assert!(cycles(&acyclic).is_empty(), "{:?}", cycles(&acyclic));
}

/// What a feature list of Cargo.toml's `[features]` table holds: `name = [...]` on one line.
fn feature(cargo: &str, name: &str) -> Option<Vec<String>> {
    let line = cargo
        .lines()
        .find(|l| l.trim_start().starts_with(&format!("{name} = [")))?;
    let inner = line.split_once('[')?.1.split_once(']')?.0;
    Some(
        inner
            .split(',')
            .map(|s| s.trim().trim_matches('"').to_string())
            .filter(|s| !s.is_empty())
            .collect(),
    )
}

/// Why a library of `gpu` alone would build the bench or plotters, if it would.
fn gpu_alone_problems(cargo: &str, lib: &str) -> Vec<String> {
    let mut out = Vec::new();
    let gpu = feature(cargo, "gpu").unwrap_or_default();
    for bad in ["dep:plotters", "bench"] {
        if gpu.iter().any(|f| f == bad) {
            out.push(format!("the gpu feature enables {bad}"));
        }
    }
    let lines: Vec<&str> = lib.lines().collect();
    for module in ["pub mod bench;", "mod font;", "pub mod report;"] {
        let gated = lines
            .iter()
            .position(|l| l.trim() == module)
            .is_some_and(|i| {
                lines[..i]
                    .iter()
                    .rev()
                    .take_while(|l| l.trim_start().starts_with('#'))
                    .any(|l| l.contains("cfg(feature = \"bench\")"))
            });
        if !gated {
            out.push(format!(
                "src/lib.rs: `{module}` is not behind the bench feature"
            ));
        }
    }
    out
}

/// The bench, its plot (plotters), compare's sheet and their font sit behind the `bench`
/// feature, which the binary enables: a library user with only `gpu` builds none of them
/// (.ci/run also builds the crate with `--no-default-features --features gpu`).
#[test]
fn the_gpu_feature_alone_builds_no_bench_and_no_plotters() {
    let cargo = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    let lib = std::fs::read_to_string(root().join("src/lib.rs")).unwrap();
    let problems = gpu_alone_problems(&cargo, &lib);
    assert!(problems.is_empty(), "{problems:?}");
    assert!(
        feature(&cargo, "cli")
            .unwrap()
            .contains(&"bench".to_string())
    );
    // Negative control: plotters back under gpu, and the bench module ungated.
    let bad_cargo = cargo.replace(
        "gpu = [\"dep:wgpu\"",
        "gpu = [\"dep:plotters\", \"dep:wgpu\"",
    );
    let bad_lib = lib.replace(
        "#[cfg(feature = \"bench\")]\npub mod bench;",
        "pub mod bench;",
    );
    let found = gpu_alone_problems(&bad_cargo, &bad_lib);
    assert_eq!(found.len(), 2, "{found:?}");
}

/// The rows of Markdown tables in `text` outside code blocks, by line number.
fn table_rows(text: &str) -> Vec<usize> {
    let mut in_code = false;
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim_start().starts_with("```") {
            in_code = !in_code;
        } else if !in_code && line.trim_start().starts_with('|') {
            rows.push(i + 1);
        }
    }
    rows
}

/// The README shows how to use the program; tables of measurements live in
/// docs/speed-and-parity.md, which it links.
#[test]
fn the_readme_holds_no_table_of_measurements() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let rows = table_rows(&readme);
    assert!(
        rows.is_empty(),
        "README.md has table rows at lines {rows:?}: move them to docs/speed-and-parity.md"
    );
    // Negative control: a table is seen, one in a code block is not.
    assert_eq!(
        table_rows("a\n| x | y |\n|---|---|\n```\n| z |\n```\n"),
        vec![2, 3]
    );
}

/// The most `var<private>` declarations shaders/ may hold: the trace shader's state is one
/// struct, `st` (src/gpu/state.rs), saved and resumed whole; the others count one
/// dispatch's work for its output.
const MAX_PRIVATE: usize = 12;

/// The shader files, each with its name relative to shaders/.
fn shader_texts() -> Vec<(String, String)> {
    let dir = root().join("shaders");
    files(&dir, &["wgsl"])
        .into_iter()
        .map(|p| {
            let name = p.strip_prefix(&dir).unwrap().display().to_string();
            (name, std::fs::read_to_string(&p).unwrap())
        })
        .collect()
}

/// The `var<private>` declarations of a WGSL text, outside comments.
fn private_vars(text: &str) -> usize {
    text.lines()
        .filter(|l| l.split("//").next().unwrap_or("").contains("var<private>"))
        .count()
}

#[test]
fn the_shader_state_is_declared_once() {
    let n: usize = shader_texts().iter().map(|(_, t)| private_vars(t)).sum();
    assert!(
        n <= MAX_PRIVATE,
        "shaders/ declare {n} var<private>, past {MAX_PRIVATE}: a field of the trace's state \
         goes into struct State (src/gpu/state.rs), which a resume record saves whole"
    );
    // Negative control: declarations are counted, comments are not.
    let text = "var<private> a: u32;\n// var<private> b: u32;\n  var<private> c: State; // x\n";
    assert_eq!(private_vars(text), 2);
}

/// The shape of a WGSL line for finding repeated code: comments dropped, every name and
/// number one placeholder (keywords kept); None for a line with no code or only braces.
fn shape(line: &str) -> Option<String> {
    const KEYWORDS: [&str; 12] = [
        "fn", "let", "var", "if", "else", "for", "loop", "return", "break", "continue", "struct",
        "select",
    ];
    let code = line.split("//").next().unwrap_or("").trim();
    if code.chars().all(|c| "{}();, ".contains(c)) {
        return None;
    }
    let mut out = String::new();
    let mut word = String::new();
    for c in code.chars().chain(std::iter::once(' ')) {
        if c.is_alphanumeric()
            || c == '_'
            || (c == '.' && word.starts_with(|d: char| d.is_ascii_digit()))
        {
            word.push(c);
            continue;
        }
        if !word.is_empty() {
            out.push_str(if KEYWORDS.contains(&word.as_str()) {
                &word
            } else {
                "x"
            });
            word.clear();
        }
        if !c.is_whitespace() {
            out.push(c);
        }
    }
    Some(out)
}

/// Runs of `min` or more code lines of the same shape in two places of `texts` (the same lines,
/// or the same with other names and numbers), as `file:line ~ file:line`. A shape that stands
/// in more than 8 places (a list of calls in a row) and a run that overlaps its own repeat are
/// not counted, as the project's `duplicates` tool does.
fn repeated_runs(texts: &[(String, String)], min: usize) -> Vec<String> {
    let mut lines: Vec<(String, usize, String)> = Vec::new();
    for (name, text) in texts {
        for (i, l) in text.lines().enumerate() {
            if let Some(s) = shape(l) {
                lines.push((name.clone(), i + 1, s));
            }
        }
    }
    let mut seen: BTreeMap<Vec<&str>, Vec<usize>> = BTreeMap::new();
    for start in 0..lines.len().saturating_sub(min - 1) {
        let window = &lines[start..start + min];
        if window.iter().any(|(f, _, _)| *f != window[0].0) {
            continue;
        }
        let key: Vec<&str> = window.iter().map(|(_, _, s)| s.as_str()).collect();
        seen.entry(key).or_default().push(start);
    }
    let mut pairs = BTreeSet::new();
    for starts in seen.values().filter(|s| s.len() > 1 && s.len() <= 8) {
        let (a, b) = (starts[0], starts[1]);
        if lines[a].0 != lines[b].0 || b - a >= min {
            pairs.insert((a, b));
        }
    }
    // A run longer than `min` is one pair: its first window's.
    (pairs.iter())
        .filter(|&&(a, b)| a == 0 || !pairs.contains(&(a - 1, b - 1)))
        .map(|&(a, b)| {
            format!(
                "{}:{} ~ {}:{}",
                lines[a].0, lines[a].1, lines[b].0, lines[b].1
            )
        })
        .collect()
}

#[test]
fn shaders_hold_no_repeated_code() {
    let found = repeated_runs(&shader_texts(), 6);
    assert!(
        found.is_empty(),
        "shaders/ repeat six or more lines (the same, or the same shape with other names): \
         {found:?}; write it once (a function, or code generated from a table: \
         src/gpu/shader/kinds.rs)"
    );
    // Negative control: a loop copied with other names into a second file is found, a
    // repeated one-line call list is not.
    let a = "fn a(x: u32) -> u32 {\n    var s = 0u;\n    for (var i = 0u; i < x; i++) {\n        s += spheres[i].radius;\n        if s > 1.0 {\n            return s;\n        }\n        s = s * 2.0;\n    }\n    return s;\n}\n";
    let b = a
        .replace("spheres", "planes")
        .replace("radius", "size")
        .replace("1.0", "2.5");
    let calls = "lo = f(lo, 1u);\n".repeat(12);
    let texts = [
        ("a.wgsl".to_string(), a.to_string()),
        ("b.wgsl".to_string(), b),
        ("c.wgsl".to_string(), calls),
    ];
    let found = repeated_runs(&texts, 6);
    assert_eq!(found, vec!["a.wgsl:1 ~ b.wgsl:1".to_string()], "{found:?}");
}
