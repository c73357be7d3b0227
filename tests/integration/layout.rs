//! The layout stays readable (issue 23): no source file over 600 lines, no function over
//! 100 lines, and no import circle between the modules of a crate. It reads the sources,
//! so it needs no build of its own and fails on the commit that breaks the rule.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The longest a source file may be, lines.
const MAX_FILE_LINES: usize = 600;

/// The longest a function may be, lines, from its `fn` line to its closing brace.
const MAX_FN_LINES: usize = 100;

/// Every `.rs` file of the repository but `target/` and hidden directories.
fn sources() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if name.starts_with('.') || name == "target" {
                continue;
            }
            if path.is_dir() {
                walk(&path, out);
            } else if name.ends_with(".rs") {
                out.push(path);
            }
        }
    }
    let mut out = Vec::new();
    walk(Path::new(env!("CARGO_MANIFEST_DIR")), &mut out);
    out.sort();
    assert!(out.len() > 50, "found only {} sources", out.len());
    out
}

fn relative(path: &Path) -> String {
    path.strip_prefix(env!("CARGO_MANIFEST_DIR"))
        .unwrap_or(path)
        .display()
        .to_string()
}

#[test]
fn no_source_file_is_over_600_lines() {
    let long: Vec<String> = sources()
        .iter()
        .filter_map(|path| {
            let lines = std::fs::read_to_string(path).ok()?.lines().count();
            (lines > MAX_FILE_LINES).then(|| format!("{} ({lines} lines)", relative(path)))
        })
        .collect();
    assert!(long.is_empty(), "over {MAX_FILE_LINES} lines: {long:#?}");
}

/// The code of a line, without its comment, its strings and its character literals.
fn code_of(line: &str) -> String {
    let chars: Vec<char> = line.chars().collect();
    let mut code = String::new();
    let mut i = 0;
    while i < chars.len() {
        match chars[i] {
            '/' if chars.get(i + 1) == Some(&'/') => break,
            '"' => {
                i += 1;
                while i < chars.len() && chars[i] != '"' {
                    i += if chars[i] == '\\' { 2 } else { 1 };
                }
            }
            // A character literal (`'{'`, `'\n'`), not a lifetime (`'a`).
            '\'' if chars.get(i + 2) == Some(&'\'') => i += 2,
            '\'' if chars.get(i + 1) == Some(&'\\') => {
                i += 2;
                while i < chars.len() && chars[i] != '\'' {
                    i += 1;
                }
            }
            c => code.push(c),
        }
        i += 1;
    }
    code
}

/// The name of the function a line starts, if it starts one.
fn starts_fn(line: &str) -> Option<&str> {
    let mut rest = line.trim_start();
    loop {
        let before = rest;
        for prefix in ["pub ", "const ", "async ", "unsafe ", "extern \"C\" "] {
            rest = rest.strip_prefix(prefix).unwrap_or(rest);
        }
        if let Some(scoped) = rest.strip_prefix("pub(") {
            rest = scoped.split_once(") ").map_or(rest, |(_, after)| after);
        }
        if rest == before {
            break;
        }
    }
    let name = rest.strip_prefix("fn ")?;
    let end = name.find(|c: char| !(c.is_alphanumeric() || c == '_'))?;
    Some(&name[..end])
}

/// Every function of a file as (name, lines).
fn functions(text: &str) -> Vec<(String, usize)> {
    let lines: Vec<&str> = text.lines().collect();
    let mut found = Vec::new();
    for (start, line) in lines.iter().enumerate() {
        let Some(name) = starts_fn(line) else {
            continue;
        };
        let mut depth = 0i32;
        let mut opened = false;
        for (offset, line) in lines[start..].iter().enumerate() {
            let code = code_of(line);
            for c in code.chars() {
                match c {
                    '{' => {
                        depth += 1;
                        opened = true;
                    }
                    '}' => depth -= 1,
                    _ => {}
                }
            }
            // A declaration without a body (a trait's) ends at its `;`.
            if !opened && code.trim_end().ends_with(';') {
                break;
            }
            if opened && depth <= 0 {
                found.push((name.to_owned(), offset + 1));
                break;
            }
        }
    }
    found
}

#[test]
fn no_function_is_over_100_lines() {
    let long: Vec<String> = sources()
        .iter()
        .flat_map(|path| {
            let text = std::fs::read_to_string(path).unwrap_or_default();
            functions(&text)
                .into_iter()
                .filter(|&(_, lines)| lines > MAX_FN_LINES)
                .map(|(name, lines)| format!("{}: {name} ({lines} lines)", relative(path)))
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(long.is_empty(), "over {MAX_FN_LINES} lines: {long:#?}");
}

/// The module path of a source file under its crate's `src/`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let mut parts: Vec<String> = file
        .strip_prefix(src)
        .expect("under src")
        .with_extension("")
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts
}

fn is_module(src: &Path, path: &[String]) -> bool {
    let base = path.iter().fold(src.to_path_buf(), |p, part| p.join(part));
    base.is_dir() || base.with_extension("rs").is_file()
}

/// The module paths a file names through `crate::` and `super::`, outside comments and
/// test modules, each as far as it goes.
fn named_paths(module: &[String], text: &str) -> Vec<Vec<String>> {
    let code: String = text
        .split("#[cfg(test)]")
        .next()
        .unwrap_or_default()
        .lines()
        .map(code_of)
        .collect::<Vec<_>>()
        .join("\n");
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    let mut paths = Vec::new();
    for (at, _) in code
        .match_indices("crate::")
        .chain(code.match_indices("super::"))
    {
        let boundary = code[..at]
            .chars()
            .last()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_' || c == ':'));
        if !boundary {
            continue;
        }
        let mut base: Vec<String> = if code[at..].starts_with("crate::") {
            Vec::new()
        } else {
            module[..module.len().saturating_sub(1)].to_vec()
        };
        // `crate::` and `super::` are both seven characters.
        let mut rest = &code[at + 7..];
        while let Some(after) = rest.strip_prefix("super::") {
            base.pop();
            rest = after;
        }
        // `crate::{a::X, b}`: the first name of each entry of the group.
        let firsts: Vec<String> = if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            group[..end]
                .split(',')
                .map(|entry| ident(entry.trim()))
                .filter(|name| !name.is_empty())
                .collect()
        } else {
            let mut names = Vec::new();
            let mut tail = rest;
            loop {
                let name = ident(tail);
                if name.is_empty() {
                    break;
                }
                tail = &tail[name.len()..];
                names.push(name);
                match tail.strip_prefix("::") {
                    Some(after) if !after.starts_with('{') => tail = after,
                    _ => break,
                }
            }
            vec![names.join("::")]
        };
        for first in firsts {
            let mut path = base.clone();
            path.extend(first.split("::").map(str::to_owned));
            paths.push(path);
        }
    }
    paths
}

/// Each crate's module graph: an edge from a module to a sibling whose items it names.
fn module_graph(src: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in std::fs::read_dir(dir).into_iter().flatten().flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    walk(src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for file in files {
        let module = module_of(src, &file);
        let text = std::fs::read_to_string(&file).unwrap_or_default();
        for target in named_paths(&module, &text) {
            let common = module
                .iter()
                .zip(&target)
                .take_while(|(a, b)| a == b)
                .count();
            if common >= module.len() || common >= target.len() {
                continue;
            }
            if !is_module(src, &target[..=common]) {
                continue;
            }
            graph
                .entry(module[..=common].join("::"))
                .or_default()
                .insert(target[..=common].join("::"));
        }
    }
    graph
}

/// A circle in the graph, if there is one.
fn circle(graph: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        graph: &BTreeMap<String, BTreeSet<String>>,
        node: &str,
        stack: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        if let Some(at) = stack.iter().position(|n| n == node) {
            let mut found = stack[at..].to_vec();
            found.push(node.to_owned());
            return Some(found);
        }
        if !done.insert(node.to_owned()) {
            return None;
        }
        stack.push(node.to_owned());
        for next in graph.get(node).into_iter().flatten() {
            if let Some(found) = visit(graph, next, stack, done) {
                return Some(found);
            }
        }
        stack.pop();
        None
    }
    let mut done = BTreeSet::new();
    graph
        .keys()
        .find_map(|node| visit(graph, node, &mut Vec::new(), &mut done))
}

#[test]
fn no_crate_has_an_import_circle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut crates: Vec<PathBuf> = std::fs::read_dir(root.join("crates"))
        .expect("crates/")
        .flatten()
        .map(|entry| entry.path().join("src"))
        .filter(|src| src.is_dir())
        .collect();
    crates.push(root.join("src"));
    let mut edges = 0;
    for src in crates {
        let graph = module_graph(&src);
        edges += graph.values().map(BTreeSet::len).sum::<usize>();
        if let Some(circle) = circle(&graph) {
            panic!("{}: {}", relative(&src), circle.join(" → "));
        }
    }
    // The check sees the imports it is meant to judge.
    assert!(edges > 40, "only {edges} module edges found");
}

/// The checks above can fail: a circle, a long function and a string that hides braces.
#[test]
fn the_layout_checks_catch_what_they_look_for() {
    let mut graph = BTreeMap::new();
    graph.insert("a".to_owned(), BTreeSet::from(["b".to_owned()]));
    graph.insert("b".to_owned(), BTreeSet::from(["a".to_owned()]));
    assert_eq!(circle(&graph).map(|c| c.len()), Some(3));
    let body = "    x += 1;\n".repeat(MAX_FN_LINES);
    let long = format!("pub(crate) fn long() {{\n{body}}}\nfn short() {{ let _ = \"}}\"; }}\n");
    assert_eq!(
        functions(&long),
        [
            ("long".to_owned(), MAX_FN_LINES + 2),
            ("short".to_owned(), 1)
        ]
    );
    let named = named_paths(
        &["guidance".to_owned(), "pairs".to_owned()],
        "use crate::{neighbours::X, report};\nuse super::bodies::Y;",
    );
    assert!(named.contains(&vec!["neighbours".to_owned()]), "{named:?}");
    assert!(
        named.contains(&vec![
            "guidance".to_owned(),
            "bodies".to_owned(),
            "Y".to_owned()
        ]),
        "{named:?}"
    );
}
