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
