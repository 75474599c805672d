//! The house's own map stays true: every module under `src/` has its line in ARCHITECTURE.md,
//! every test module is named there, and the crate doc names every top-level module.

use std::collections::BTreeSet;
use std::path::Path;

/// The module names directly inside `dir` (file stems and folders; `mod` and tests left out).
fn modules_in(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter_map(|p| {
            let name = p.file_name()?.to_str()?.to_string();
            if p.is_dir() {
                Some(name)
            } else {
                let stem = name.strip_suffix(".rs")?;
                (stem != "mod" && !stem.starts_with("tests")).then(|| stem.to_string())
            }
        })
        .collect()
}

fn architecture() -> String {
    std::fs::read_to_string("ARCHITECTURE.md").unwrap()
}

#[test]
fn every_module_of_every_src_folder_has_its_line_in_architecture_md() {
    let arch = architecture();
    let mut missing = Vec::new();
    for folder in modules_in(Path::new("src")) {
        let dir = Path::new("src").join(&folder);
        if !dir.is_dir() {
            continue;
        }
        let Some(row) = arch
            .lines()
            .find(|l| l.starts_with(&format!("| `{folder}/`")))
        else {
            missing.push(format!("no row for src/{folder}/"));
            continue;
        };
        for m in modules_in(&dir) {
            if !row.contains(&format!("`{m}`")) && !row.contains(&format!("`{m}/`")) {
                missing.push(format!("src/{folder}/{m}"));
            }
        }
    }
    for file in modules_in(Path::new("src")) {
        let is_file = Path::new("src").join(format!("{file}.rs")).is_file();
        if is_file && !["lib", "main"].contains(&file.as_str()) {
            let named = arch
                .lines()
                .any(|l| l.starts_with("| ") && l.contains(&format!("`{file}.rs`")));
            if !named {
                missing.push(format!("src/{file}.rs"));
            }
        }
    }
    assert!(
        missing.is_empty(),
        "not in ARCHITECTURE.md's table: {missing:?}"
    );
}

#[test]
fn every_test_module_is_named_in_architecture_md() {
    let arch = architecture();
    let tests = std::fs::read_to_string("tests/tests.rs").unwrap();
    let section = arch.split("## Tests").nth(1).expect("a Tests section");
    let missing: Vec<&str> = tests
        .lines()
        .filter_map(|l| l.strip_prefix("mod ")?.strip_suffix(';'))
        .filter(|m| *m != "support" && !section.contains(&format!("`{m}`")))
        .collect();
    assert!(
        missing.is_empty(),
        "test modules not in ARCHITECTURE.md: {missing:?}"
    );
}

#[test]
fn the_crate_doc_names_every_top_level_module() {
    let lib = std::fs::read_to_string("src/lib.rs").unwrap();
    let doc: String = lib
        .lines()
        .filter(|l| l.starts_with("//!"))
        .collect::<Vec<_>>()
        .join("\n");
    let missing: Vec<&str> = lib
        .lines()
        .filter_map(|l| l.strip_prefix("pub mod ")?.strip_suffix(';'))
        .filter(|m| !doc.contains(&format!("[`{m}`]")))
        .collect();
    assert!(
        missing.is_empty(),
        "src/lib.rs's crate doc does not name {missing:?}"
    );
}

/// README stays a quickstart: at most 200 lines, its two set-up commands the ones CI runs, and
/// every page it links to exists (the rest of the manual lives in docs/).
#[test]
fn readme_is_short_its_test_command_is_cis_and_its_links_resolve() {
    let readme = std::fs::read_to_string("README.md").unwrap();
    let lines = readme.lines().count();
    assert!(lines <= 200, "README.md has {lines} lines");
    let setup = readme
        .split("## Set-up")
        .nth(1)
        .and_then(|s| s.split("```sh").nth(1))
        .and_then(|s| s.split("```").next())
        .expect("a Set-up section with a sh block");
    let commands: Vec<&str> = setup
        .lines()
        .filter_map(|l| l.split('#').next().map(str::trim))
        .filter(|l| !l.is_empty())
        .collect();
    assert_eq!(commands.len(), 2, "{commands:?}");
    assert!(commands[0].starts_with("cargo run --release -- teach --map maps/"));
    let ci = std::fs::read_to_string(".ci/run").unwrap();
    assert!(
        ci.lines().any(|l| l.trim().ends_with(commands[1])),
        "`{}` is not what .ci/run runs",
        commands[1]
    );
    let mut broken = Vec::new();
    for part in readme.split("](").skip(1) {
        let target = part.split(')').next().unwrap_or("");
        let file = target.split('#').next().unwrap_or("");
        if !file.is_empty() && !file.starts_with("http") && !Path::new(file).exists() {
            broken.push(target.to_string());
        }
    }
    assert!(broken.is_empty(), "README links to missing {broken:?}");
}

/// The library's layers, lowest first, written once: a module may import only from a layer
/// before its own (modules of one layer import nothing of each other). `cli` (the binary, under
/// `src/cli/` with `main.rs`) sits above them all and imports the library as `hiirl::`.
const LAYERS: &[&[&str]] = &[
    &["choice", "cpu", "threads"],
    &["world"],
    &["irl"],
    &["teach"],
    &["report"],
    &["store"],
    &["tui"],
    &["bench"],
];

/// The module path of a source file under `src/` (`src/teach/shard.rs` is `teach::shard`,
/// `src/world/mod.rs` is `world`, `src/lib.rs` and `src/main.rs` are the crate root).
fn module_of(rel: &Path) -> Vec<String> {
    let mut parts: Vec<String> = rel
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

/// `text` without comments, string and char literals, and without `#[cfg(test)]` modules at the
/// end of a file (a test may reach anywhere to check its module).
fn code_of(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let b = text.as_bytes();
    let mut i = 0;
    while i < b.len() {
        if text[i..].starts_with("#[cfg(test)]\nmod ")
            || text[i..].starts_with("#[cfg(test)]\npub mod ")
        {
            // Skip to the module's closing brace at the start of a line.
            match text[i..].find("\n}") {
                Some(end) => i += end + 2,
                None => break,
            }
        } else if text[i..].starts_with("//") {
            i += text[i..].find('\n').unwrap_or(text.len() - i);
        } else if text[i..].starts_with("/*") {
            i += text[i..].find("*/").map_or(text.len() - i, |e| e + 2);
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == b'\'' && i + 2 < b.len() && (b[i + 2] == b'\'' || b[i + 1] == b'\\') {
            // A char literal ('x', '\n', '\u{..}'); a lifetime has no closing quote nearby.
            let end = text[i + 1..].find('\'').map_or(1, |e| e + 2);
            i += end;
        } else {
            let ch = text[i..].chars().next().unwrap_or(' ');
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The module paths a file at module `me` names through `crate::` and `super::` (each as far as
/// its path of lower-case segments goes; `crate::{a::X, b}` names `a::X` and `b`).
fn paths_named(me: &[String], code: &str) -> Vec<Vec<String>> {
    let mut found = Vec::new();
    let mut rest = code;
    while let Some(at) = [rest.find("crate::"), rest.find("super::")]
        .into_iter()
        .flatten()
        .min()
    {
        let before_ok = rest[..at].chars().next_back().is_none_or(|c| !is_ident(c));
        let mut tail = &rest[at..];
        let mut base: Vec<String> = Vec::new();
        if let Some(t) = tail.strip_prefix("crate::") {
            tail = t;
        } else {
            let mut up = 0;
            while let Some(t) = tail.strip_prefix("super::") {
                up += 1;
                tail = t;
            }
            base = me[..me.len().saturating_sub(up)].to_vec();
        }
        rest = tail;
        if !before_ok {
            continue;
        }
        let heads: Vec<&str> = if let Some(group) = tail.strip_prefix('{') {
            let mut depth = 1;
            let end = group
                .char_indices()
                .find(|&(_, c)| {
                    depth += match c {
                        '{' => 1,
                        '}' => -1,
                        _ => 0,
                    };
                    depth == 0
                })
                .map_or(group.len(), |(e, _)| e);
            // Only the group's top level: items separated by commas outside inner braces.
            let mut items = Vec::new();
            let (mut d, mut start) = (0, 0);
            for (k, c) in group[..end].char_indices() {
                match c {
                    '{' => d += 1,
                    '}' => d -= 1,
                    ',' if d == 0 => {
                        items.push(group[start..k].trim());
                        start = k + 1;
                    }
                    _ => {}
                }
            }
            items.push(group[start..end].trim());
            items
        } else {
            vec![tail]
        };
        for head in heads {
            let path: Vec<String> = head
                .split("::")
                .map_while(|seg| {
                    let seg: String = seg.trim().chars().take_while(|&c| is_ident(c)).collect();
                    (!seg.is_empty() && seg.starts_with(|c: char| c.is_ascii_lowercase()))
                        .then_some(seg)
                })
                .collect();
            let mut full = base.clone();
            full.extend(path);
            found.push(full);
        }
    }
    found
}

/// Every `.rs` file under `dir`, as paths relative to `root`.
fn rust_files(root: &Path, dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(root, &p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p.strip_prefix(root).unwrap().to_path_buf());
        }
    }
}

/// Each import between two modules of `src/`: (importing module, imported module), the imported
/// one cut to the deepest module that exists.
fn module_imports() -> Vec<(Vec<String>, Vec<String>)> {
    let root = Path::new("src");
    let mut files = Vec::new();
    rust_files(root, root, &mut files);
    let modules: BTreeSet<Vec<String>> = files.iter().map(|f| module_of(f)).collect();
    let mut edges = Vec::new();
    for f in &files {
        let me = module_of(f);
        let code = code_of(&std::fs::read_to_string(root.join(f)).unwrap());
        for mut to in paths_named(&me, &code) {
            while !to.is_empty() && !modules.contains(&to) {
                to.pop();
            }
            if !to.is_empty() && to != me {
                edges.push((me.clone(), to));
            }
        }
    }
    edges.sort();
    edges.dedup();
    edges
}

fn layer_of(top: &str) -> Option<usize> {
    LAYERS.iter().position(|l| l.contains(&top))
}

#[test]
fn no_module_imports_a_layer_above_its_own() {
    let mut wrong = Vec::new();
    for (from, to) in module_imports() {
        let (Some(a), Some(b)) = (from.first(), to.first()) else {
            continue;
        };
        if a == b || a == "cli" {
            continue;
        }
        match (layer_of(a), layer_of(b)) {
            (Some(la), Some(lb)) if lb < la => {}
            (la, lb) => wrong.push(format!(
                "{} imports {} (layers {la:?} -> {lb:?})",
                from.join("::"),
                to.join("::")
            )),
        }
    }
    assert!(
        wrong.is_empty(),
        "imports that run up or across: {wrong:#?}"
    );
}

#[test]
fn no_two_sibling_modules_import_each_other_round_a_circle() {
    // For each import, the two children of the modules' deepest common ancestor it joins
    // (a module and its own submodules are one unit here).
    let mut graph: std::collections::BTreeMap<Vec<String>, BTreeSet<(String, String)>> =
        Default::default();
    for (from, to) in module_imports() {
        let n = from.iter().zip(&to).take_while(|(a, b)| a == b).count();
        if n == from.len() || n == to.len() {
            continue;
        }
        let parent = from[..n].to_vec();
        graph
            .entry(parent)
            .or_default()
            .insert((from[n].clone(), to[n].clone()));
    }
    let mut circles = Vec::new();
    for (parent, arrows) in &graph {
        let reaches = |from: &str, goal: &str| {
            let mut seen = BTreeSet::new();
            let mut stack = vec![from.to_string()];
            while let Some(x) = stack.pop() {
                for (a, b) in arrows {
                    if *a == x && seen.insert(b.clone()) {
                        stack.push(b.clone());
                    }
                }
            }
            seen.contains(goal)
        };
        for (a, b) in arrows {
            if reaches(b, a) {
                circles.push(format!(
                    "under `{}`: {a} -> {b} -> ... -> {a}",
                    parent.join("::")
                ));
            }
        }
    }
    assert!(circles.is_empty(), "circular imports: {circles:#?}");
}

#[test]
fn the_import_reader_sees_grouped_super_and_crate_paths() {
    let me: Vec<String> = vec!["teach".into(), "shard".into()];
    let code = code_of(
        "use crate::{world::{MapError, World}, irl::net::NetKind};\nuse super::driver::Run;\n// use crate::tui;\nlet s = \"crate::store\";\n#[cfg(test)]\nmod tests {\n    use crate::store;\n}\n",
    );
    let named = paths_named(&me, &code);
    let named: Vec<String> = named.iter().map(|p| p.join("::")).collect();
    assert_eq!(named, ["world", "irl::net", "teach::driver"]);
}

/// The folders of a machine that a record must not name (issue 31): what ran in them reruns
/// nowhere else.
const MACHINE_FOLDERS: [&str; 4] = ["/tmp/", "/work/", "/root/", "/home/"];

/// Every text file under `path` (itself, if a file), in path order.
fn text_files(path: &Path, into: &mut Vec<(std::path::PathBuf, String)>) {
    if path.is_dir() {
        let mut entries: Vec<_> = std::fs::read_dir(path)
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        entries.sort();
        for p in entries {
            text_files(&p, into);
        }
    } else if let Ok(text) = std::fs::read_to_string(path) {
        into.push((path.to_path_buf(), text));
    }
}

/// README.md, ARCHITECTURE.md and docs/ (the results' recorded commands too) name no absolute
/// folder of the machine that wrote them: every command there reruns from the repository root.
#[test]
fn no_doc_names_a_machines_temporary_home_or_work_folder() {
    let mut files = Vec::new();
    for root in ["README.md", "ARCHITECTURE.md", "docs"] {
        text_files(Path::new(root), &mut files);
    }
    assert!(files.len() > 100, "only {} files read", files.len());
    let mut found = Vec::new();
    for (path, text) in &files {
        for (i, line) in text.lines().enumerate() {
            if let Some(f) = MACHINE_FOLDERS.iter().find(|f| line.contains(*f)) {
                let at = line.find(f).unwrap_or(0);
                let piece: String = line[at..].chars().take(60).collect();
                found.push(format!("{}:{}: {piece}", path.display(), i + 1));
            }
        }
    }
    assert!(
        found.is_empty(),
        "{} lines name a folder of a machine:\n{}",
        found.len(),
        found.join("\n")
    );
}
