//! The `hiirl` binary: `info` on a good map (JSON) and on a bad map (exit code 2).

use std::process::Command;

fn hiirl(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run hiirl")
}

#[test]
fn info_json_on_grid12() {
    let out = hiirl(&["info", "maps/grid12.ron", "--json"]);
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["name"], "grid12");
    assert_eq!(v["states"], 76);
    assert_eq!(v["optimal_steps"], 24);
    assert_eq!(v["actions"].as_array().map(Vec::len), Some(5));
    assert_eq!(v["start"]["cell"], serde_json::json!([3, 2]));
    assert_eq!(v["goal"]["states"][0]["cell"], serde_json::json!([8, 3]));
    assert_eq!(v["subgoals"].as_array().map(Vec::len), Some(3));
    let tests = v["test_starts"].as_array().expect("test starts").len();
    assert!(tests >= 5);
    assert_eq!(
        v["test_optimal_steps"].as_array().map(Vec::len),
        Some(tests)
    );
    assert!(v["train_starts"].as_array().is_some_and(|t| t.len() >= 5));
}

#[test]
fn info_text_on_grid16() {
    let out = hiirl(&["info", "maps/grid16.ron"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("states:        152"), "{text}");
    assert!(text.contains("optimal steps: 37"), "{text}");
}

#[test]
fn info_on_a_bad_map_exits_2_with_the_place() {
    let out = hiirl(&["info", "tests/bad_maps/subgoal_in_wall.ron"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("tests/bad_maps/subgoal_in_wall.ron:15:28: subgoal Cell(2, 4) is in a wall"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn help_lists_info() {
    let out = hiirl(&["--help"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("info"));
}
