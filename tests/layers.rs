//! The house's layers, held by a test: every module of the library imports a name from the
//! module that defines it (never through lib.rs's re-exports), and no module reaches up to a
//! layer above its own, in the order the crate docs give. One edge up is allowed and named:
//! the renderers, the lens they draw through and the `Renderer` trait return
//! `crate::error::Error`.
//!
//! The sources are read as tokens, not lines: `use` trees (braces over any number of lines,
//! `self`, renames, globs) and paths in code (`crate::scene::Light::new()`, `super::x`,
//! `self::y`, `$crate::z`) are resolved to the module they reach from where they are written
//! (the file's module and any inline `mod` around them), with comments and string literals
//! left out. syn is in Cargo.lock, but only as proc-macros' host dependency; a tokenizer of
//! this size keeps it out of the test build and reads macro bodies too, which syn leaves as
//! token streams.

use std::path::{Path, PathBuf};

/// The library's top-level modules, lowest first; modules of one rank may use each other.
const LAYERS: &[(&str, u8)] = &[
    ("output", 0),
    ("color", 0),
    ("file_name", 0),
    ("scene", 1),
    ("frame", 2),
    ("aov", 3),
    ("shadow", 3),
    ("shadow_names", 3),
    ("render", 4),
    ("lens", 4),
    ("shading", 5),
    ("cpu", 6),
    ("gpu", 6),
    ("golden", 7),
    ("driver_env", 7),
    ("error", 8),
    ("harness", 9),
    ("dataset", 9),
];

/// Upward edges kept on purpose: (from, to).
const ALLOWED: &[(&str, &str)] = &[("render", "error"), ("lens", "error"), ("cpu", "error"), ("gpu", "error")];

fn rank(module: &str) -> Option<u8> {
    LAYERS.iter().find(|(m, _)| *m == module).map(|(_, r)| *r)
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src/ is readable") {
        let path = entry.expect("an entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// A token of Rust source with its line: an identifier or keyword (`$crate` is `crate`), `::`,
/// or one other punctuation character. Comments, literals and whitespace make none.
#[derive(Debug, Clone, PartialEq)]
struct Token {
    text: String,
    line: usize,
}

/// `source` as tokens.
fn tokens(source: &str) -> Vec<Token> {
    let s: Vec<char> = source.chars().collect();
    let (mut out, mut i, mut line) = (Vec::new(), 0, 1);
    // Skips a quoted literal whose opening quote is at `i`, honoring backslash escapes.
    let quoted = |mut i: usize, line: &mut usize, close: char| {
        i += 1;
        while i < s.len() && s[i] != close {
            if s[i] == '\\' {
                i += 1;
            }
            if s.get(i) == Some(&'\n') {
                *line += 1;
            }
            i += 1;
        }
        i + 1
    };
    while i < s.len() {
        let c = s[i];
        let next = s.get(i + 1).copied();
        if c == '\n' {
            line += 1;
            i += 1;
        } else if c.is_whitespace() {
            i += 1;
        } else if c == '/' && next == Some('/') {
            while i < s.len() && s[i] != '\n' {
                i += 1;
            }
        } else if c == '/' && next == Some('*') {
            // Block comments nest in Rust.
            let mut depth = 0;
            while i < s.len() {
                if s[i] == '/' && s.get(i + 1) == Some(&'*') {
                    depth += 1;
                    i += 2;
                } else if s[i] == '*' && s.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    line += usize::from(s[i] == '\n');
                    i += 1;
                }
            }
        } else if c == '"' {
            i = quoted(i, &mut line, '"');
        } else if c == '\'' {
            // A character literal ('a', '\n', '\u{1F600}'), or a lifetime ('a), which has no
            // closing quote after one character.
            if next == Some('\\') {
                i = quoted(i, &mut line, '\'');
            } else if s.get(i + 2) == Some(&'\'') {
                i += 3;
            } else {
                i += 1;
            }
        } else if c.is_ascii_digit() {
            while i < s.len()
                && (s[i].is_alphanumeric()
                    || s[i] == '_'
                    || (s[i] == '.' && s.get(i + 1).is_some_and(char::is_ascii_digit)))
            {
                i += 1;
            }
        } else if c.is_alphabetic() || c == '_' || (c == '$' && next.is_some_and(|n| n.is_alphabetic())) {
            let start = i + usize::from(c == '$');
            i = start;
            while i < s.len() && (s[i].is_alphanumeric() || s[i] == '_') {
                i += 1;
            }
            let word: String = s[start..i].iter().collect();
            // Raw strings (r"…", r#"…"#, br…, cr…) may hold quotes: find their own end.
            if matches!(word.as_str(), "r" | "br" | "cr") && matches!(s.get(i), Some('"' | '#')) {
                let hashes = s[i..].iter().take_while(|&&h| h == '#').count();
                if s.get(i + hashes) == Some(&'"') {
                    i += hashes + 1;
                    while i < s.len()
                        && !(s[i] == '"' && s[i + 1..].iter().take(hashes).filter(|&&h| h == '#').count() == hashes)
                    {
                        line += usize::from(s[i] == '\n');
                        i += 1;
                    }
                    i += 1 + hashes;
                    continue;
                }
            }
            // Byte and C string or character literals: b"…", b'x', c"…".
            if matches!(word.as_str(), "b" | "c") && matches!(s.get(i), Some('"' | '\'')) {
                continue;
            }
            out.push(Token { text: word, line });
        } else if c == ':' && next == Some(':') {
            out.push(Token { text: "::".into(), line });
            i += 2;
        } else {
            out.push(Token { text: c.to_string(), line });
            i += 1;
        }
    }
    out
}

/// Every path of `source` that starts at `crate`, `super` or `self` (in `use` trees or in
/// code), resolved to its segments below the crate root, with its line. `module` is the file's
/// module path (`["scene", "gltf"]` for src/scene/gltf/mod.rs or its siblings' parent).
fn crate_paths(source: &str, module: &[String]) -> Vec<(usize, Vec<String>)> {
    let toks = tokens(source);
    let mut found = Vec::new();
    // Inline modules around the current token: (name, the brace depth inside them).
    let (mut inline, mut depth): (Vec<(String, usize)>, usize) = (Vec::new(), 0);
    let mut i = 0;
    while i < toks.len() {
        let here: Vec<String> = module.iter().cloned().chain(inline.iter().map(|(m, _)| m.clone())).collect();
        match toks[i].text.as_str() {
            "{" => depth += 1,
            "}" => {
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
                depth = depth.saturating_sub(1);
            }
            "mod" if toks.get(i + 2).is_some_and(|t| t.text == "{") => {
                inline.push((toks[i + 1].text.clone(), depth + 1));
                depth += 1;
                i += 3;
                continue;
            }
            "use" => {
                let (mut j, mut leaves) = (i + 1, Vec::new());
                use_tree(&toks, &mut j, Vec::new(), &mut leaves);
                for (line, path, _) in leaves {
                    if let Some(resolved) = resolve(&path, &here) {
                        found.push((line, resolved));
                    }
                }
                i = j;
                continue;
            }
            "crate" | "super" | "self" if toks.get(i + 1).is_some_and(|t| t.text == "::") => {
                // A path in code: segments joined by `::`, up to a turbofish or anything else.
                let line = toks[i].line;
                let mut path = vec![toks[i].text.clone()];
                let mut j = i + 1;
                while toks.get(j).is_some_and(|t| t.text == "::")
                    && toks.get(j + 1).is_some_and(|t| t.text.chars().all(|c| c.is_alphanumeric() || c == '_'))
                {
                    path.push(toks[j + 1].text.clone());
                    j += 2;
                }
                if let Some(resolved) = resolve(&path, &here) {
                    found.push((line, resolved));
                }
                i = j;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    found
}

/// A leaf of a use tree: its line, its path and the name it binds where renamed (`as`).
type Leaf = (usize, Vec<String>, Option<String>);

/// Reads one use tree at `toks[*j]` (after `use`, or inside braces) below `prefix`, pushing each
/// leaf: `a::b`, `a::{b, c::{self, d}}` (`self` names `c`), `a::*`, `a::b as c`.
fn use_tree(toks: &[Token], j: &mut usize, prefix: Vec<String>, out: &mut Vec<Leaf>) {
    let text = |j: usize| toks.get(j).map(|t| t.text.as_str());
    let mut path = prefix;
    if text(*j) == Some("::") {
        *j += 1; // `use ::other_crate::…`
    }
    loop {
        match text(*j) {
            Some("{") => {
                *j += 1;
                while let Some(t) = text(*j) {
                    match t {
                        "}" => break,
                        "," => *j += 1,
                        _ => {
                            let at = *j;
                            use_tree(toks, j, path.clone(), out);
                            *j = (*j).max(at + 1); // past anything that is no tree
                        }
                    }
                }
                *j += 1;
                return;
            }
            Some("*") => {
                path.push("*".into());
                out.push((toks[*j].line, path, None));
                *j += 1;
                return;
            }
            Some(word) if word.chars().all(|c| c.is_alphanumeric() || c == '_') => {
                let line = toks[*j].line;
                if word != "self" || path.is_empty() {
                    path.push(word.to_string());
                }
                *j += 1;
                if text(*j) == Some("::") {
                    *j += 1;
                    continue;
                }
                let alias = (text(*j) == Some("as")).then(|| text(*j + 1).unwrap_or_default().to_string());
                *j += if alias.is_some() { 2 } else { 0 };
                out.push((line, path, alias));
                return;
            }
            _ => return,
        }
    }
}

/// `path` below the crate root, read from module `here`; `None` for a path into another crate.
fn resolve(path: &[String], here: &[String]) -> Option<Vec<String>> {
    let mut at: Vec<String> = match path.first().map(String::as_str) {
        Some("crate") => Vec::new(),
        Some("self" | "super") => here.to_vec(),
        _ => return None,
    };
    let mut rest = &path[usize::from(path[0] != "super")..];
    while let Some(("super", tail)) = rest.split_first().map(|(h, t)| (h.as_str(), t)) {
        at.pop();
        rest = tail;
    }
    at.extend(rest.iter().cloned());
    Some(at)
}

/// The names lib.rs brings into the crate root (`pub use module::{A, B};`, or any `use` at its
/// top level: a private one is as visible to the modules below).
fn root_exports(lib: &str) -> Vec<String> {
    let toks = tokens(lib);
    let (mut names, mut depth, mut i) = (Vec::new(), 0usize, 0);
    while i < toks.len() {
        match toks[i].text.as_str() {
            "{" => depth += 1,
            "}" => depth = depth.saturating_sub(1),
            "use" if depth == 0 => {
                let (mut j, mut leaves) = (i + 1, Vec::new());
                use_tree(&toks, &mut j, Vec::new(), &mut leaves);
                names.extend(leaves.into_iter().filter_map(|(_, p, alias)| alias.or(p.last().cloned())));
                i = j;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    names.retain(|n| n != "*");
    names
}

/// The file's module path below the crate root: src/gpu/cache.rs is gpu::cache,
/// src/gpu/mod.rs is gpu, src/lib.rs the root.
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
    let file = parts.pop().expect("a file name");
    let stem = file.trim_end_matches(".rs");
    if !matches!(stem, "mod" | "lib" | "main") {
        parts.push(stem.to_string());
    }
    parts
}

/// What breaks the layers in `source`, the file `rel` under src/ (of top-level module `top`).
fn violations(rel: &Path, source: &str, exports: &[String]) -> Vec<String> {
    let module = module_of(rel);
    let top = module.first().cloned().unwrap_or_default();
    let own = rank(&top).unwrap_or_else(|| panic!("src/{top}: a module missing from LAYERS"));
    let mut wrong = Vec::new();
    for (line, path) in crate_paths(source, &module) {
        let at = format!("src/{}:{line}", rel.display());
        let name = path.first().map_or("*", String::as_str);
        if name == "*" {
            wrong.push(format!("{at}: a glob of the crate root takes lib.rs's re-exports; import from the modules"));
        } else if exports.iter().any(|e| e == name) {
            wrong.push(format!("{at}: crate::{name} goes through lib.rs's re-export; import it from its module"));
        } else if let Some(theirs) = rank(name)
            && theirs > own
            && !ALLOWED.contains(&(top.as_str(), name))
        {
            wrong.push(format!("{at}: {top} reaches {}, a layer above it", path.join("::")));
        }
    }
    wrong
}

#[test]
fn modules_import_from_where_names_are_defined_and_never_from_a_layer_above() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let exports = root_exports(&std::fs::read_to_string(src.join("lib.rs")).expect("lib.rs"));
    assert!(exports.iter().any(|n| n == "GpuRenderer"), "lib.rs's re-exports were not found: {exports:?}");
    let mut files = Vec::new();
    rust_files(&src, &mut files);
    let mut wrong = Vec::new();
    let mut read = 0;
    for file in &files {
        let rel = file.strip_prefix(&src).expect("under src/");
        let top = module_of(rel).first().cloned().unwrap_or_default();
        if matches!(top.as_str(), "" | "cli") {
            continue; // the crate root and the binary's own modules
        }
        wrong.extend(violations(rel, &std::fs::read_to_string(file).expect("readable"), &exports));
        read += 1;
    }
    assert!(read > 50, "only {read} files of the library were read");
    assert!(wrong.is_empty(), "{} imports break the layers:\n{}", wrong.len(), wrong.join("\n"));
}

#[test]
fn the_check_sees_what_it_must() {
    let exports: Vec<String> = ["Frame", "Error", "GpuRenderer"].map(String::from).to_vec();
    let check = |file: &str, source: &str| violations(Path::new(file), source, &exports);
    // Allowed: own and lower layers, the named upward edge, other crates, comments, strings.
    let fine = "use crate::scene::{Light, shapes::{self, quad}};\nuse super::x::*;\nuse std::fmt;\n\
                // use crate::harness::Suite;\n/* crate::golden::X /* nested */ crate::gpu::Y */\n\
                let s = \"crate::harness::Z\"; let r = r#\"crate::gpu::\"W\"\"#; let c = '\"';\n\
                fn f<'a>(x: &'a str) -> crate::error::Error { crate::color::srgb(1.0) }\n\
                mod tests { use super::*; }\n";
    assert_eq!(check("render.rs", fine), Vec::<String>::new());
    // A group wrapped over lines that reaches up, and a re-exported name inside it.
    let wrapped = "use crate::{\n    scene::Light,\n    harness::{\n        Suite,\n    },\n    Frame,\n};\n";
    let found = check("scene/mod.rs", wrapped);
    assert_eq!(found.len(), 2, "{found:#?}");
    assert!(found[0].contains("src/scene/mod.rs:4: scene reaches harness::Suite"), "{found:#?}");
    assert!(found[1].contains("src/scene/mod.rs:6: crate::Frame goes through lib.rs's re-export"), "{found:#?}");
    // super:: out of a module's own root, and super::super from two levels down.
    assert_eq!(check("gpu/mod.rs", "use super::harness::Suite;").len(), 1);
    assert_eq!(check("gpu/mod.rs", "use super::Frame;").len(), 1);
    assert_eq!(check("scene/gltf/images.rs", "let m = super::super::super::gpu::Ctx::new();").len(), 1);
    assert_eq!(check("scene/gltf/images.rs", "use super::super::mesh::Mesh;"), Vec::<String>::new());
    // Paths in code and in macros, `$crate` and `self::` inside an inline module.
    assert_eq!(check("frame/mod.rs", "let g = crate::golden::compare(&a, &b);").len(), 1);
    assert_eq!(check("frame/mod.rs", "macro_rules! m { () => { $crate::aov::Aov::Depth }; }").len(), 1);
    assert_eq!(check("color.rs", "mod inner { fn f() { self::g(); super::h(); } }"), Vec::<String>::new());
    assert_eq!(check("scene/mod.rs", "use crate::*;").len(), 1);
    // A rename names the path it renames.
    assert_eq!(check("scene/mod.rs", "use crate::gpu::GpuContext as Context;").len(), 1);
    let lib = "pub use frame::{Color, Frame};\n/// doc\npub use error::{\n    Error,\n    Result as R,\n};\nmod x;\nuse y::Z;\n\
               mod inner { use w::Hidden; }\n";
    assert_eq!(root_exports(lib), ["Color", "Frame", "Error", "R", "Z"]);
}
