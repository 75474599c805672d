//! Smoke runs of `hiirl replay` and `hiirl experiment` on grid12: outputs exist, parse, and
//! HI-IRL reaches the oracle.

use crate::support;
use std::process::Command;

fn hiirl() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hiirl"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

#[test]
fn replay_json_has_the_summary_keys() {
    let out = hiirl()
        .args([
            "replay",
            "--map",
            "maps/grid12.ron",
            "--method",
            "hiirl",
            "--seed",
            "1",
            "--rounds",
            "2",
            "--iters",
            "20",
            "--json",
        ])
        .output()
        .unwrap();
    support::assert_ok(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in [
        "map",
        "method",
        "seed",
        "oracle_steps",
        "curve",
        "demo_steps_to_oracle",
    ] {
        assert!(v.get(key).is_some(), "missing {key} in {v}");
    }
    assert_eq!(v["map"], "grid12");
    // `--rounds 2` stops after two training rounds (the initial one and one interaction round).
    assert_eq!(v["curve"].as_array().unwrap().len(), 2);
    assert_eq!(v["oracle_steps"], 26.0);
}

#[test]
fn a_small_experiment_writes_results_figures_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = hiirl()
        .args([
            "experiment",
            "--maps",
            "maps/grid12.ron",
            "--methods",
            "maxent,hiirl",
            "--seeds",
            "1",
            "--rounds",
            "2",
            "--iters",
            "20",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    support::assert_ok(&out);
    let results = support::results_json(dir.path());
    let runs = results["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    let hiirl = runs.iter().find(|r| r["method"] == "hiirl").unwrap();
    assert!(
        hiirl["demo_steps_to_oracle"].is_u64(),
        "HI-IRL did not reach the oracle: {hiirl}"
    );
    let summary = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(summary.contains("| HI-IRL |"), "{summary}");
    let svg = std::fs::read_to_string(dir.path().join("grid12.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("HI-IRL"));
    let png = std::fs::read(dir.path().join("grid12.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

#[test]
fn unknown_method_is_a_clear_error() {
    let out = hiirl()
        .args(["replay", "--map", "maps/grid12.ron", "--method", "dagger"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("invalid value 'dagger' for '--method"),
        "{err}"
    );
}

/// grid12 under another `name`, written to `path`.
fn renamed_grid12(path: &std::path::Path, name: &str) {
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron"),
    )
    .unwrap();
    let edited = text.replacen("name: \"grid12\"", &format!("name: {name:?}"), 1);
    assert_ne!(edited, text);
    std::fs::write(path, edited).unwrap();
}

#[test]
fn figure_names_are_safe_unique_slugs_of_the_map_names() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a").join("b");
    let maps = [
        ("m1.ron", "../../escaped"),
        ("m2.ron", "../../escaped"),
        ("m3.ron", "with/slash"),
    ];
    for (file, name) in maps {
        renamed_grid12(&dir.path().join(file), name);
    }
    let list = maps
        .iter()
        .map(|(f, _)| dir.path().join(f).display().to_string())
        .collect::<Vec<_>>()
        .join(",");
    let run = hiirl()
        .args([
            "experiment",
            "--methods",
            "hiirl",
            "--seeds",
            "1",
            "--rounds",
            "1",
            "--iters",
            "2",
            "--maps",
            &list,
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    support::assert_ok(&run);
    for stem in ["______escaped", "______escaped-2", "with_slash"] {
        for ext in ["svg", "png"] {
            let f = out.join(format!("{stem}.{ext}"));
            assert!(f.is_file(), "missing {}", f.display());
        }
    }
    // Nothing was written outside --out.
    for outside in [
        dir.path().join("escaped.svg"),
        dir.path().join("escaped.png"),
    ] {
        assert!(!outside.exists(), "{} was written", outside.display());
    }
    let mut names: Vec<_> = std::fs::read_dir(dir.path().join("a"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(names, ["b"]);
}

#[test]
fn an_unusable_out_folder_is_named_and_refused_before_any_run() {
    let dir = tempfile::tempdir().unwrap();
    let blocker = dir.path().join("file");
    std::fs::write(&blocker, "x").unwrap();
    let out = blocker.join("results");
    let started = std::time::Instant::now();
    let run = hiirl()
        .args(["experiment", "--maps", "maps/grid12.ron", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success());
    assert!(
        err.contains(&format!(
            "cannot create the output folder {}",
            out.display()
        )),
        "{err}"
    );
    // The default experiment is 80 runs of minutes each: refusing took no run at all.
    assert!(started.elapsed() < std::time::Duration::from_secs(20));
    assert!(run.stdout.is_empty());
}

#[test]
fn an_experiment_with_a_noisy_teacher_records_it_in_results_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = hiirl()
        .args([
            "experiment",
            "--maps",
            "maps/grid12.ron",
            "--methods",
            "hiirl",
            "--net",
            "tabular",
            "--teacher",
            "boltzmann:2",
            "--seeds",
            "1",
            "--rounds",
            "2",
            "--iters",
            "10",
            "--out",
        ])
        .arg(dir.path())
        .output()
        .unwrap();
    support::assert_ok(&out);
    let results = support::results_json(dir.path());
    let runs = results["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 1);
    assert_eq!(runs[0]["teacher"], "boltzmann:2");
    assert_eq!(runs[0]["net"], "tabular");
    let summary = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(summary.contains("Teacher: `boltzmann:2`"), "{summary}");
}
