//! The shape of the source tree (issue #21, `docs/architecture.md`): imports only point down the
//! layers, no two files import each other through a circle, and no function is longer than
//! 150 lines.
//!
//! The checks read `src/` as text. Comments, string and character literals are blanked first
//! (so a path in a doc comment or a message is not an import); every `crate::…` and `super::…`
//! path left, in a `use` item or inline, including `{…}` groups, names the deepest module of
//! `src/` it reaches, and that is an edge from the file's module to it. A module using an item
//! of one of its ancestors (`super::Result` in a child of `aero`) is not an edge: the parent's
//! `mod.rs` is the module's interface and declares its children. Test modules
//! (`#[cfg(test)] mod …`) are left out: they may reach anything.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, bottom to top, by top-level module of `src/` (`docs/architecture.md`).
const LAYERS: &[(&str, usize)] = &[
    ("autodiff", 0),
    ("nlp", 0),
    ("integrators", 0),
    ("table", 0),
    ("config", 1),
    ("earth", 2),
    ("atmosphere", 2),
    ("vehicle", 2),
    ("aero", 2),
    ("dynamics", 2),
    ("meco", 2),
    ("propagate", 2),
    ("ocp", 3),
    ("recovery", 4),
    ("verify", 4),
    ("batch", 5),
    ("surrogate", 5),
    ("study", 6),
    ("report", 6),
    ("cli", 7),
];

/// The longest function allowed in `src/`, lines from its signature to its closing brace.
const MAX_FUNCTION_LINES: usize = 150;

fn src_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let mut entries: Vec<_> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            src_files(&p, out);
        } else if p.extension().is_some_and(|e| e == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file of `src/` (`src/aero/mod.rs` → `["aero"]`, `src/lib.rs` → `[]`).
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap().with_extension("");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

/// The text with comments and the contents of string and character literals replaced by
/// spaces (line breaks kept, so line numbers stay).
fn blank_comments_and_literals(text: &str) -> String {
    let c: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let blank = |ch: char| if ch == '\n' { '\n' } else { ' ' };
    let mut i = 0;
    while i < c.len() {
        let next = c.get(i + 1).copied();
        if c[i] == '/' && next == Some('/') {
            while i < c.len() && c[i] != '\n' {
                out.push(' ');
                i += 1;
            }
        } else if c[i] == '/' && next == Some('*') {
            let mut depth = 0;
            while i < c.len() {
                if c[i] == '/' && c.get(i + 1) == Some(&'*') {
                    depth += 1;
                    out.push_str("  ");
                    i += 2;
                } else if c[i] == '*' && c.get(i + 1) == Some(&'/') {
                    depth -= 1;
                    out.push_str("  ");
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    out.push(blank(c[i]));
                    i += 1;
                }
            }
        } else if c[i] == 'r'
            && (next == Some('"') || next == Some('#'))
            && (i == 0 || !(c[i - 1].is_alphanumeric() || c[i - 1] == '_'))
        {
            // raw string r#"…"#
            let mut j = i + 1;
            let mut hashes = 0;
            while c.get(j) == Some(&'#') {
                hashes += 1;
                j += 1;
            }
            if c.get(j) != Some(&'"') {
                out.push(c[i]);
                i += 1;
                continue;
            }
            out.push_str(&" ".repeat(j - i + 1));
            i = j + 1;
            while i < c.len() {
                if c[i] == '"' && (0..hashes).all(|k| c.get(i + 1 + k) == Some(&'#')) {
                    out.push_str(&" ".repeat(hashes + 1));
                    i += hashes + 1;
                    break;
                }
                out.push(blank(c[i]));
                i += 1;
            }
        } else if c[i] == '"' {
            out.push(' ');
            i += 1;
            while i < c.len() && c[i] != '"' {
                if c[i] == '\\' {
                    out.push(' ');
                    i += 1;
                }
                if i < c.len() {
                    out.push(blank(c[i]));
                    i += 1;
                }
            }
            out.push(' ');
            i += 1;
        } else if c[i] == '\'' {
            // a character literal ('x', '\n', '\u{…}'); otherwise a lifetime
            let end = if next == Some('\\') {
                (i + 2..c.len().min(i + 12)).find(|&k| c[k] == '\'')
            } else if c.get(i + 2) == Some(&'\'') {
                Some(i + 2)
            } else {
                None
            };
            match end {
                Some(e) => {
                    out.push_str(&" ".repeat(e - i + 1));
                    i = e + 1;
                }
                None => {
                    out.push(c[i]);
                    i += 1;
                }
            }
        } else {
            out.push(c[i]);
            i += 1;
        }
    }
    out
}

/// The text up to its first test module (`#[cfg(test)]` followed by `mod`).
fn without_test_modules(code: &str) -> &str {
    let mut from = 0;
    while let Some(k) = code[from..].find("#[cfg(test)]") {
        let at = from + k;
        let rest = code[at + "#[cfg(test)]".len()..].trim_start();
        if rest.starts_with("mod ") || rest.starts_with("pub mod ") {
            return &code[..at];
        }
        from = at + 1;
    }
    code
}

fn is_ident(ch: char) -> bool {
    ch.is_alphanumeric() || ch == '_'
}

/// Every path the code names from `crate::` or `super::`, as module paths from the crate root
/// (`super` resolved against `module`), with `{…}` groups expanded.
fn paths_named(code: &str, module: &[String]) -> Vec<Vec<String>> {
    let tokens = tokenize(code);
    let mut out = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        let t = tokens[i].as_str();
        let preceded_by_path = i > 0 && tokens[i - 1] == "::";
        if (t == "crate" || t == "super") && !preceded_by_path {
            let mut base: Vec<String> = if t == "crate" {
                Vec::new()
            } else {
                // `super` of `a/b.rs` and of `a/b/mod.rs` (both module a::b) is `a`
                module[..module.len().saturating_sub(1)].to_vec()
            };
            let mut j = i + 1;
            while j + 1 < tokens.len() && tokens[j] == "::" && tokens[j + 1] == "super" {
                base.pop();
                j += 2;
            }
            let end = expand(&tokens, j, base, &mut out);
            i = end.max(i + 1);
        } else {
            i += 1;
        }
    }
    out
}

/// Expands the path continuing at `tokens[j]` (expected `::`) from `prefix`; returns the index
/// after it.
fn expand(
    tokens: &[String],
    mut j: usize,
    mut prefix: Vec<String>,
    out: &mut Vec<Vec<String>>,
) -> usize {
    loop {
        if j + 1 >= tokens.len() || tokens[j] != "::" {
            out.push(prefix);
            return j;
        }
        let t = &tokens[j + 1];
        if t == "{" {
            j += 2;
            loop {
                if j >= tokens.len() {
                    return j;
                }
                if tokens[j] == "}" {
                    return j + 1;
                }
                if tokens[j] == "," {
                    j += 1;
                    continue;
                }
                // one element of the group: an identifier path (or self / *)
                let mut p = prefix.clone();
                if tokens[j] != "self" && tokens[j] != "*" {
                    p.push(tokens[j].clone());
                }
                j = expand(tokens, j + 1, p, out);
                // skip `as name`
                if j < tokens.len() && tokens[j] == "as" {
                    j += 2;
                }
            }
        } else if t.chars().all(is_ident) {
            prefix.push(t.clone());
            j += 2;
        } else {
            out.push(prefix);
            return j + 1;
        }
    }
}

fn tokenize(code: &str) -> Vec<String> {
    let c: Vec<char> = code.chars().collect();
    let mut t = Vec::new();
    let mut i = 0;
    while i < c.len() {
        if is_ident(c[i]) {
            let s = i;
            while i < c.len() && is_ident(c[i]) {
                i += 1;
            }
            t.push(c[s..i].iter().collect());
        } else if c[i] == ':' && c.get(i + 1) == Some(&':') {
            t.push("::".into());
            i += 2;
        } else if c[i].is_whitespace() {
            i += 1;
        } else {
            t.push(c[i].to_string());
            i += 1;
        }
    }
    t
}

struct Tree {
    /// Module path → file (relative to the crate).
    modules: BTreeMap<Vec<String>, String>,
    /// Module path → blanked code.
    code: BTreeMap<Vec<String>, String>,
}

fn read_tree() -> Tree {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    src_files(&src, &mut files);
    let mut modules = BTreeMap::new();
    let mut code = BTreeMap::new();
    for f in files {
        let m = module_of(&src, &f);
        let text = std::fs::read_to_string(&f).unwrap();
        modules.insert(
            m.clone(),
            format!("src/{}", f.strip_prefix(&src).unwrap().display()),
        );
        code.insert(m, blank_comments_and_literals(&text));
    }
    Tree { modules, code }
}

/// The file-level import graph: module → modules it names (the deepest module of each path).
fn import_graph(tree: &Tree) -> BTreeMap<Vec<String>, BTreeSet<Vec<String>>> {
    let mut g = BTreeMap::new();
    for (m, code) in &tree.code {
        let mut to = BTreeSet::new();
        for p in paths_named(without_test_modules(code), m) {
            let target = (0..=p.len())
                .rev()
                .map(|k| p[..k].to_vec())
                .find(|q| tree.modules.contains_key(q))
                .unwrap_or_default();
            let ancestor = target.len() <= m.len() && m[..target.len()] == target[..];
            if !ancestor {
                to.insert(target);
            }
        }
        g.insert(m.clone(), to);
    }
    g
}

fn layer_of(m: &[String]) -> Option<usize> {
    match m.first() {
        None => Some(8),
        Some(top) if top == "main" || top == "lib" => Some(8),
        Some(top) => LAYERS.iter().find(|(n, _)| n == top).map(|(_, l)| *l),
    }
}

fn name(tree: &Tree, m: &[String]) -> String {
    tree.modules.get(m).cloned().unwrap_or_else(|| m.join("::"))
}

/// The imports that point up the layers, and the modules without a layer.
fn upward_imports(tree: &Tree) -> Vec<String> {
    let g = import_graph(tree);
    let mut faults = Vec::new();
    for (a, tos) in &g {
        let Some(la) = layer_of(a) else {
            faults.push(format!("{}: no layer (add it to LAYERS)", name(tree, a)));
            continue;
        };
        for b in tos {
            if let Some(lb) = layer_of(b) {
                if lb > la {
                    faults.push(format!(
                        "{} (layer {la}) imports {} (layer {lb})",
                        name(tree, a),
                        name(tree, b)
                    ));
                }
            }
        }
    }
    faults
}

#[test]
fn every_module_has_a_layer_and_imports_point_down() {
    let faults = upward_imports(&read_tree());
    assert!(faults.is_empty(), "upward imports:\n{}", faults.join("\n"));
}

/// The import circles between files (strongly connected components of two or more files).
fn import_circles(tree: &Tree) -> Vec<String> {
    let g = import_graph(tree);
    // Tarjan's strongly connected components; a component of two or more files is a circle
    let nodes: Vec<&Vec<String>> = g.keys().collect();
    let index_of: BTreeMap<&Vec<String>, usize> =
        nodes.iter().enumerate().map(|(i, m)| (*m, i)).collect();
    let adj: Vec<Vec<usize>> = nodes
        .iter()
        .map(|m| {
            g[*m]
                .iter()
                .filter_map(|t| index_of.get(t).copied())
                .collect()
        })
        .collect();
    let n = nodes.len();
    let (mut index, mut low, mut on) = (vec![usize::MAX; n], vec![0; n], vec![false; n]);
    let (mut stack, mut counter, mut circles) = (Vec::new(), 0, Vec::new());
    #[allow(clippy::too_many_arguments)]
    fn visit(
        v: usize,
        adj: &[Vec<usize>],
        index: &mut [usize],
        low: &mut [usize],
        on: &mut [bool],
        stack: &mut Vec<usize>,
        counter: &mut usize,
        circles: &mut Vec<Vec<usize>>,
    ) {
        index[v] = *counter;
        low[v] = *counter;
        *counter += 1;
        stack.push(v);
        on[v] = true;
        for &w in &adj[v] {
            if index[w] == usize::MAX {
                visit(w, adj, index, low, on, stack, counter, circles);
                low[v] = low[v].min(low[w]);
            } else if on[w] {
                low[v] = low[v].min(index[w]);
            }
        }
        if low[v] == index[v] {
            let mut comp = Vec::new();
            while let Some(w) = stack.pop() {
                on[w] = false;
                comp.push(w);
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                circles.push(comp);
            }
        }
    }
    for v in 0..n {
        if index[v] == usize::MAX {
            visit(
                v,
                &adj,
                &mut index,
                &mut low,
                &mut on,
                &mut stack,
                &mut counter,
                &mut circles,
            );
        }
    }
    circles
        .iter()
        .map(|c| {
            c.iter()
                .map(|&i| name(tree, nodes[i]))
                .collect::<Vec<_>>()
                .join(" ↔ ")
        })
        .collect()
}

#[test]
fn no_import_circles_between_files() {
    let circles = import_circles(&read_tree());
    assert!(
        circles.is_empty(),
        "import circles:\n{}",
        circles.join("\n")
    );
}

/// Functions (`fn` items, methods included) longer than `MAX_FUNCTION_LINES`, as
/// `file:line name (lines)`.
fn long_functions(tree: &Tree) -> Vec<String> {
    let mut long = Vec::new();
    for (m, code) in &tree.code {
        let lines: Vec<&str> = code.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let toks = tokenize(line);
            let Some(k) = toks.iter().position(|t| t == "fn") else {
                continue;
            };
            // an item: only qualifiers before `fn`, a name after it
            let qualifiers = [
                "pub", "(", ")", "crate", "super", "self", "in", "const", "async", "unsafe",
                "extern",
            ];
            if !toks[..k].iter().all(|t| qualifiers.contains(&t.as_str()))
                || toks.get(k + 1).is_none_or(|t| !t.chars().all(is_ident))
            {
                continue;
            }
            // the body: from the first `{` after the signature to its matching `}`
            let (mut depth, mut opened) = (0i64, false);
            let mut end = None;
            'scan: for (j, l) in lines.iter().enumerate().skip(i) {
                for ch in l.chars() {
                    match ch {
                        '{' => {
                            depth += 1;
                            opened = true;
                        }
                        '}' => depth -= 1,
                        ';' if !opened => break 'scan,
                        _ => {}
                    }
                    if opened && depth == 0 {
                        end = Some(j);
                        break 'scan;
                    }
                }
            }
            if let Some(e) = end {
                let n = e - i + 1;
                if n > MAX_FUNCTION_LINES {
                    long.push(format!(
                        "{}:{} {} ({n} lines)",
                        name(tree, m),
                        i + 1,
                        toks[k + 1]
                    ));
                }
            }
        }
    }
    long
}

#[test]
fn no_function_in_src_is_longer_than_150_lines() {
    let tree = read_tree();
    let long = long_functions(&tree);
    assert!(
        long.is_empty(),
        "functions over {MAX_FUNCTION_LINES} lines:\n{}",
        long.join("\n")
    );
}

/// The checks find what they look for: an upward path, a circle, a grouped import and a long
/// function in synthetic code.
#[test]
fn the_checks_see_grouped_imports_literals_and_long_bodies() {
    let code = blank_comments_and_literals(
        "use crate::{aero::Model, ocp::{self, Solve}};\n// crate::cli::x\nlet s = \"crate::study\";\nlet c = '{';\nfn f() { super::lower::hermite(); }\n",
    );
    let m = vec!["atmosphere".to_string(), "upper".to_string()];
    let p = paths_named(&code, &m);
    assert!(
        p.contains(&vec!["aero".to_string(), "Model".to_string()]),
        "{p:?}"
    );
    assert!(p.contains(&vec!["ocp".to_string()]), "{p:?}");
    assert!(
        p.contains(&vec!["ocp".to_string(), "Solve".to_string()]),
        "{p:?}"
    );
    assert!(
        p.contains(&vec![
            "atmosphere".to_string(),
            "lower".to_string(),
            "hermite".to_string()
        ]),
        "{p:?}"
    );
    assert!(
        !p.iter()
            .any(|q| q.first().is_some_and(|s| s == "cli" || s == "study")),
        "{p:?}"
    );
    let body = format!(
        "pub(crate) fn long() {{\n{}}}\n",
        "    let x = 1;\n".repeat(MAX_FUNCTION_LINES)
    );
    let mut tree = Tree {
        modules: BTreeMap::new(),
        code: BTreeMap::new(),
    };
    tree.code
        .insert(vec!["x".into()], blank_comments_and_literals(&body));
    assert_eq!(long_functions(&tree).len(), 1);
}

/// On a synthetic tree the layer check finds an upward import and a module without a layer,
/// and the circle check a circle through three files but not a child using its parent.
#[test]
fn the_checks_find_an_upward_import_and_a_circle() {
    let mut tree = Tree {
        modules: BTreeMap::new(),
        code: BTreeMap::new(),
    };
    let mut add = |m: &[&str], code: &str| {
        let m: Vec<String> = m.iter().map(|s| s.to_string()).collect();
        tree.modules
            .insert(m.clone(), format!("src/{}.rs", m.join("/")));
        tree.code.insert(m, blank_comments_and_literals(code));
    };
    add(&["ocp"], "use crate::study::Run;\n");
    add(&["study"], "");
    add(&["aero"], "pub fn f() {}\n");
    add(&["aero", "a"], "use super::b::X;\nuse super::f;\n");
    add(&["aero", "b"], "use crate::aero::c::Y;\n");
    add(&["aero", "c"], "fn g() { super::a::h(); }\n");
    add(&["rocket"], "");
    let up = upward_imports(&tree);
    assert!(
        up.iter()
            .any(|f| f.contains("src/ocp.rs (layer 3) imports src/study.rs")),
        "{up:?}"
    );
    assert!(
        up.iter().any(|f| f.contains("src/rocket.rs: no layer")),
        "{up:?}"
    );
    let circles = import_circles(&tree);
    assert_eq!(circles.len(), 1, "{circles:?}");
    for f in ["src/aero/a.rs", "src/aero/b.rs", "src/aero/c.rs"] {
        assert!(circles[0].contains(f), "{circles:?}");
    }
}
