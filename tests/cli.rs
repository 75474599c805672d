//! The `hiirl` binary: `info` on a good map (JSON), on a bad map (exit code 2), and on map paths that are pipes, FIFOs or devices; flag checks (ranges, typed options, `replay --watch`); `teach`'s question after a bad save.

use crate::support;
use std::process::Command;

use crate::support::hiirl;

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
fn info_on_terrain16_lists_the_classes_and_the_optimal_costs_in_text_and_json() {
    let out = hiirl(&["info", "maps/terrain16.ron", "--json"]);
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    // The classes as the map file names them, each with cells on the map.
    let terrain = v["terrain"].as_array().expect("terrain");
    let classes: Vec<(&str, &str, f64)> = terrain
        .iter()
        .map(|t| {
            (
                t["char"].as_str().unwrap_or(""),
                t["name"].as_str().unwrap_or(""),
                t["cost"].as_f64().unwrap_or(f64::NAN),
            )
        })
        .collect();
    assert_eq!(
        classes,
        [
            ("m", "mud", 4.0),
            ("r", "river", 20.0),
            ("=", "bridge", 1.0)
        ]
    );
    let cells: u64 = terrain
        .iter()
        .map(|t| t["cells"].as_u64().unwrap_or(0))
        .sum();
    assert!(terrain.iter().all(|t| t["cells"].as_u64() > Some(0)));
    assert!(cells < v["states"].as_u64().expect("states"));
    // A cost is never below the steps (every entry costs at least 1), and the oracle mean is
    // the mean of the test costs.
    let steps = v["optimal_steps"].as_f64().expect("steps");
    let cost = v["optimal_cost"].as_f64().expect("cost");
    assert!(cost >= steps);
    let test_costs: Vec<f64> = v["test_optimal_cost"]
        .as_array()
        .expect("test costs")
        .iter()
        .map(|c| c.as_f64().expect("reachable"))
        .collect();
    let test_steps = v["test_optimal_steps"].as_array().expect("test steps");
    assert_eq!(test_costs.len(), test_steps.len());
    for (c, d) in test_costs.iter().zip(test_steps) {
        assert!(*c >= d.as_f64().expect("reachable"));
    }
    assert!(test_costs
        .iter()
        .zip(test_steps)
        .any(|(c, d)| Some(*c) > d.as_f64()));
    let mean = test_costs.iter().sum::<f64>() / test_costs.len() as f64;
    let oracle = v["oracle_cost_mean"].as_f64().expect("oracle mean");
    assert!((oracle - mean).abs() < 1e-9);

    let out = hiirl(&["info", "maps/terrain16.ron"]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("'m' mud, cost 4"), "{text}");
    assert!(text.contains("'r' river, cost 20"), "{text}");
    assert!(text.contains(&format!("least cost:    {cost} ")), "{text}");
    // On a terrain map every figure a person compares is a cost: no steps beside them.
    assert!(!text.contains("steps"), "{text}");
    assert!(text.contains(&format!("cost {}", test_costs[0])), "{text}");
    assert!(
        text.contains(&format!("oracle mean cost: {oracle:.2}")),
        "{text}"
    );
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

/// Run `cmd` (`hiirl`, or a shell that runs it) from the crate root; fail if it takes over 10 s.
fn hiirl_promptly(mut cmd: Command) -> std::process::Output {
    use std::time::{Duration, Instant};
    let mut child = cmd
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawn");
    let start = Instant::now();
    while child.try_wait().expect("wait").is_none() {
        if start.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            panic!("hiirl did not answer within 10 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    child.wait_with_output().expect("output")
}

#[test]
fn info_on_a_fifo_with_no_writer_answers_at_once() {
    let dir = tempfile::tempdir().expect("tempdir");
    let fifo = dir.path().join("map.ron");
    let made = Command::new("mkfifo").arg(&fifo).status().expect("mkfifo");
    assert!(made.success());
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hiirl"));
    cmd.arg("info").arg(&fifo);
    let out = hiirl_promptly(cmd);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        err.trim_end(),
        format!(
            "error: {}: the map path is a pipe that gave no data (a named pipe that nothing writes to?)",
            fifo.display()
        )
    );
}

#[test]
fn info_reads_a_map_from_process_substitution() {
    for map in ["maps/grid12.ron", "maps/parking.ron"] {
        let mut cmd = Command::new("bash");
        cmd.args(["-c", r#""$0" info --json <(cat "$1")"#])
            .arg(env!("CARGO_BIN_EXE_hiirl"))
            .arg(map);
        let out = hiirl_promptly(cmd);
        assert!(
            out.status.success(),
            "{map}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let name = std::path::Path::new(map)
            .file_stem()
            .and_then(|s| s.to_str());
        assert_eq!(v["name"].as_str(), name);
    }
}

#[test]
fn info_refuses_an_endless_pipe_and_a_device_at_once() {
    let mut cmd = Command::new("bash");
    cmd.args(["-c", r#""$0" info <(cat /dev/zero)"#])
        .arg(env!("CARGO_BIN_EXE_hiirl"));
    let out = hiirl_promptly(cmd);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.ends_with(": the map file is larger than the limit of 4194304 bytes (4 MiB)\n"),
        "{err}"
    );
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hiirl"));
    cmd.args(["info", "/dev/zero"]);
    let out = hiirl_promptly(cmd);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr),
        "error: /dev/zero: the map path is a device or socket, not a map file; give a regular file or a pipe\n"
    );
}

#[test]
fn info_refuses_terminal_escapes_in_the_name_with_exit_2() {
    let out = hiirl(&["info", "tests/bad_maps/name_control_char.ron"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!err.contains('\u{1b}'), "{err:?}");
    assert!(
        err.contains(
            "name_control_char.ron:4:14: the map name contains the control character U+001B"
        ),
        "{err}"
    );
}

#[test]
fn info_refuses_an_out_of_range_setting_with_exit_2() {
    let out = hiirl(&["info", "tests/bad_maps/settings_gamma_one.ron"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("settings_gamma_one.ron:19:42: setting gamma = 1 is out of range"),
        "{err}"
    );
}

/// `hiirl ARGS` must be refused by the command line itself: exit code 2, `want` in stderr,
/// nothing on stdout (so no run started).
fn refused(args: &[&str], want: &str) {
    let out = hiirl(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    assert!(err.contains(want), "{args:?}: {err}");
    assert!(out.stdout.is_empty(), "{args:?} printed output");
}

#[test]
fn numeric_flags_are_refused_with_their_range() {
    let cases: &[(&[&str], &str)] = &[
        (
            &["replay", "--step-thr", "4294967295"],
            "4294967295 is not in 0..=10000",
        ),
        (&["replay", "--iters", "0"], "0 is not in 1..=100000"),
        (
            &["replay", "--iters", "18446744073709551615"],
            "is not in 1..=100000",
        ),
        (&["replay", "--rounds", "1002"], "1002 is not in 0..=1001"),
        (
            &["replay", "--lr", "0"],
            "lr = 0 is out of range: it must be a finite number greater than 0",
        ),
        (&["replay", "--lr", "inf"], "lr = inf is out of range"),
        (&["replay", "--lr", "NaN"], "lr = NaN is out of range"),
        (&["replay", "--lambda", "-1"], "lambda = -1 is out of range"),
        (
            &["replay", "--lambda", "nan"],
            "lambda = NaN is out of range",
        ),
        (
            &["replay", "--lambda-min", "0"],
            "lambda_min = 0 is out of range",
        ),
        (&["replay", "--lr", "fast"], "`fast` is not a number"),
        (&["experiment", "--iters", "0"], "0 is not in 1..=100000"),
        (&["experiment", "--rounds", "0"], "0 is not in 1..=1000"),
        (&["experiment", "--jobs", "0"], "0 is not in 1..=64"),
        (
            &["experiment", "--seeds", "1001"],
            "1001 is not in 1..=1000",
        ),
    ];
    for (args, want) in cases {
        refused(args, want);
    }
}

#[test]
fn zero_seeds_zero_bench_steps_and_zero_protocol_rounds_are_refused() {
    refused(&["experiment", "--seeds", "0"], "0 is not in 1..=1000");
    refused(&["bench", "--steps", "0"], "0 is not in 1..=100000");
    // T = 0 would be a run that asks for nothing: refused rather than silently running a round.
    refused(
        &[
            "replay",
            "--map",
            "maps/grid12.ron",
            "--protocol-rounds",
            "0",
        ],
        "0 is not in 1..=1000",
    );
}

#[test]
fn a_bad_method_or_net_gives_one_message_with_the_allowed_values_everywhere() {
    // clap's message for a typed option: the bad value, the flag, and every allowed value.
    for (args, flag) in [
        (&["replay", "--method", "dagger"][..], "--method <METHOD>"),
        (&["teach", "--method", "dagger"], "--method <METHOD>"),
        (
            &["experiment", "--methods", "hiirl,dagger"],
            "--methods <METHODS>",
        ),
    ] {
        refused(args, &format!("invalid value 'dagger' for '{flag}'"));
        refused(args, "[possible values: maxent, hiirl, wos, wr]");
    }
    for (args, flag) in [
        (&["replay", "--net", "mlp"][..], "--net <NET>"),
        (&["teach", "--net", "mlp"], "--net <NET>"),
        (&["experiment", "--net", "mlp"], "--net <NET>"),
        (&["bench", "--nets", "map-fcn,mlp"], "--nets <NETS>"),
    ] {
        refused(args, &format!("invalid value 'mlp' for '{flag}'"));
        for net in ["map-fcn", "state-cnn"] {
            refused(args, net);
        }
    }
}

#[test]
fn watch_refuses_every_flag_but_the_run_args_and_names_it() {
    for flag in [
        &["--iters", "3"][..],
        &["--rounds", "1"],
        &["--lr", "0.1"],
        &["--json"],
        &["--save", "x"],
        &["--load", "x.ron"],
        &["--session", "x.ron"],
    ] {
        let mut args = vec!["replay", "--watch"];
        args.extend_from_slice(flag);
        refused(
            &args,
            &format!("the argument '--watch' cannot be used with '{}", flag[0]),
        );
    }
}

#[test]
fn a_map_whose_settings_are_out_of_range_is_refused_before_any_run() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron"),
    )
    .unwrap();
    // grid12 has no settings of its own: add one with a discount of 1.
    let map = dir.path().join("gamma1.ron");
    let edited = text.replacen("name:", "settings: (gamma: Some(1.0)),\n    name:", 1);
    assert_ne!(edited, text);
    std::fs::write(&map, edited).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .current_dir(dir.path())
        .args(["replay", "--iters", "1", "--map"])
        .arg(&map)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("gamma = 1 is out of range: it must be greater than 0 and less than 1"),
        "{err}"
    );
    assert!(out.stdout.is_empty());
}

#[test]
fn teach_asks_before_a_fresh_session_when_the_save_is_bad_and_leaves_it_untouched() {
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.ron");
    std::fs::write(&bad, "not a session").unwrap();
    // The command asks on stdin (the library returns the bad save): "n", or no answer at all,
    // starts nothing and says so with a failing exit code, nothing written.
    for answer in ["n\n", ""] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_hiirl"))
            .current_dir(dir.path())
            .args(["teach", "--load"])
            .arg(&bad)
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut stdin = child.stdin.take().unwrap();
        stdin.write_all(answer.as_bytes()).unwrap();
        drop(stdin);
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{answer:?}: {err}");
        assert!(err.contains("not a valid session"), "{err}");
        assert!(
            err.contains(
                "was not touched. Start a fresh session on the map given maps/grid12.ron instead? [y/N]"
            ),
            "{err}"
        );
        assert!(err.contains("no session started"), "{err}");
        assert_eq!(std::fs::read_to_string(&bad).unwrap(), "not a session");
        assert!(!dir.path().join("saves").exists(), "a session was started");
    }
}

#[test]
fn a_bad_teacher_is_refused_everywhere_with_the_allowed_forms() {
    for args in [
        &["replay", "--teacher", "noisy:1.5"][..],
        &["replay", "--watch", "--teacher", "noisy:1.5"],
        &["teach", "--auto", "--teacher", "noisy:1.5"],
        &["experiment", "--teacher", "noisy:1.5"],
    ] {
        refused(args, "invalid value 'noisy:1.5' for '--teacher <TEACHER>'");
        refused(args, "EPS must be from 0 to 1");
        refused(args, "expert, noisy:EPS (0 <= EPS <= 1) or boltzmann:BETA");
    }
    refused(
        &["replay", "--teacher", "greedy"],
        "unknown teacher `greedy`",
    );
    // A person teaches unless --auto: an automated teacher without it is refused.
    refused(
        &["teach", "--teacher", "noisy:0.2"],
        "the following required arguments were not provided",
    );
}

#[test]
fn replay_with_the_tabular_net_and_a_noisy_teacher_records_both() {
    let out = hiirl(&[
        "replay",
        "--map",
        "maps/grid12.ron",
        "--net",
        "tabular",
        "--teacher",
        "noisy:0.3",
        "--rounds",
        "2",
        "--json",
    ]);
    support::assert_ok(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    assert_eq!(v["teacher"], "noisy:0.3");
    assert_eq!(v["net"], "tabular");
    assert_eq!(v["curve"].as_array().map(Vec::len), Some(2));
    // The expert's runs leave the field out, as results.json always had them.
    let expert = hiirl(&[
        "replay",
        "--map",
        "maps/grid12.ron",
        "--rounds",
        "0",
        "--json",
    ]);
    let e: serde_json::Value = serde_json::from_slice(&expert.stdout).expect("JSON");
    assert!(e.get("teacher").is_none(), "{e}");
    assert!(e.get("map").is_some(), "{e}");
}

#[test]
fn lambda_alone_is_accepted_but_a_floor_above_it_is_not() {
    let out = hiirl(&[
        "replay",
        "--map",
        "maps/grid12.ron",
        "--lambda",
        "10",
        "--rounds",
        "0",
        "--json",
    ]);
    support::assert_ok(&out);
    // The pair is checked once the map is read, as a map's own out-of-range settings are.
    let both = hiirl(&[
        "replay",
        "--map",
        "maps/grid12.ron",
        "--lambda",
        "10",
        "--lambda-min",
        "20",
        "--rounds",
        "0",
    ]);
    let err = String::from_utf8_lossy(&both.stderr);
    assert!(!both.status.success(), "{err}");
    assert!(
        err.contains("lambda_min = 20 is out of range: it must be at most lambda, which is 10"),
        "{err}"
    );
    assert!(both.stdout.is_empty());
}

/// `replay --subgoals suggested` records the source in its JSON; without the flag the key is
/// absent, as before; `wr` ignores the flag (its stars are random by definition).
#[test]
fn replay_records_the_subgoal_source_only_when_given() {
    let run = |extra: &[&str]| {
        let mut args = vec![
            "replay",
            "--map",
            "maps/terrain16.ron",
            "--net",
            "tabular",
            "--rounds",
            "1",
            "--json",
        ];
        args.extend_from_slice(extra);
        let out = hiirl(&args);
        support::assert_ok(&out);
        serde_json::from_slice::<serde_json::Value>(&out.stdout).expect("JSON")
    };
    let suggested = run(&["--subgoals", "suggested"]);
    assert_eq!(suggested["subgoals"], "suggested");
    let plain = run(&[]);
    assert!(plain.get("subgoals").is_none(), "{plain}");
    let wr = run(&["--method", "wr", "--subgoals", "suggested"]);
    assert!(wr.get("subgoals").is_none(), "{wr}");
    refused(
        &["replay", "--subgoals", "mine"],
        "unknown star source `mine`: use map, random, suggested, suggested-start, suggested-changes, every:K (K >= 1) or jitter:R (R >= 1)",
    );
}

#[test]
fn bench_names_the_cpu_and_the_build_in_text_and_json() {
    let here = hiirl::cpu::MadeOn::here();
    let args = [
        "bench",
        "--maps",
        "maps/grid12.ron",
        "--nets",
        "tabular",
        "--steps",
        "1",
    ];
    let out = hiirl(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with(&format!("cpu: {}\n", here.cpu)), "{text}");
    assert!(text.contains(&format!("hiirl: {}\n", here.hiirl)), "{text}");
    let out = hiirl(&[&args[..], &["--json"]].concat());
    let doc: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(doc["cpu_line"], here.cpu.as_str());
    assert_eq!(doc["hiirl"], here.hiirl.as_str());
    assert!(
        doc["lines"].as_array().is_some_and(|l| !l.is_empty()),
        "{doc}"
    );
}

/// M6: `--load` goes on with the saved run's settings, so a run flag beside it is refused by name
/// rather than silently dropped (`--session` takes them: a changed learner), and `--session`
/// refuses `--map` (the answers are the save's map's).
#[test]
fn load_refuses_run_flags_instead_of_dropping_them() {
    let dir = tempfile::tempdir().expect("temp dir");
    let run = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_hiirl"))
            .args(args)
            .arg("--map")
            .arg(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron"))
            .current_dir(dir.path())
            .output()
            .expect("run hiirl")
    };
    let made = run(&[
        "replay", "--net", "tabular", "--rounds", "1", "--iters", "2", "--save", "s",
    ]);
    support::assert_ok(&made);
    for flag in [
        &["--iters", "500"][..],
        &["--teacher", "boltzmann:3"],
        &["--method", "maxent"],
        &["--net", "tabular"],
        &["--lr", "0.1"],
        &["--subgoals", "random"],
        &["--solver", "reference"],
        &["--seed", "4"],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_hiirl"))
            .args(["replay", "--load", "saves/s.ron", "--rounds", "1"])
            .args(flag)
            .current_dir(dir.path())
            .output()
            .expect("run hiirl");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag:?}: {err}");
        assert!(
            err.contains("'--load <PATH>' cannot be used with") && err.contains(flag[0]),
            "{flag:?}: {err}"
        );
    }
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron");
    let out = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args(["replay", "--session", "saves/s.ron", "--map"])
        .arg(&map)
        .current_dir(dir.path())
        .output()
        .expect("run hiirl");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("'--session <PATH>' cannot be used with") && err.contains("--map"),
        "{err}"
    );
    // --rounds and --save still go with --load.
    let on = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args([
            "replay",
            "--load",
            "saves/s.ron",
            "--rounds",
            "1",
            "--save",
            "t",
        ])
        .current_dir(dir.path())
        .output()
        .expect("run hiirl");
    support::assert_ok(&on);
}

/// H6: a terrain cost too small to plan on is refused at its line:col (exit 2) by replay and
/// bench, not an empty curve with exit 0 or a panic.
#[test]
fn a_terrain_cost_too_small_to_plan_on_is_refused_everywhere() {
    let map = "tests/bad_maps/terrain_tiny_cost.ron";
    for args in [
        &[
            "replay", "--map", map, "--net", "tabular", "--rounds", "2", "--iters", "2",
        ][..],
        &[
            "replay", "--map", map, "--net", "tabular", "--rounds", "2", "--iters", "2", "--json",
        ],
        &["bench", "--maps", map, "--nets", "tabular", "--steps", "1"],
        &[
            "experiment",
            "--maps",
            map,
            "--methods",
            "hiirl",
            "--net",
            "tabular",
            "--seeds",
            "1",
            "--out",
            "/nonexistent/never",
        ],
    ] {
        let out = hiirl(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(":16:46: terrain class 1 (\"water\"): cost = 1e-300 is out of range"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{err}");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            !stdout.contains("test steps") && !stdout.contains("round"),
            "{args:?}: {stdout}"
        );
    }
}

/// L2: an error's cause is said once.
#[test]
fn an_error_says_its_cause_once() {
    for args in [
        &[
            "experiment",
            "merge",
            "no-such-shards",
            "--out",
            "/nonexistent/never",
        ][..],
        &["replay", "--load", "no-such-save.ron"],
    ] {
        let out = hiirl(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success());
        assert_eq!(
            err.matches("No such file or directory").count(),
            1,
            "{args:?}: {err}"
        );
    }
}

/// M5: HIIRL_THREADS out of range or not a number is refused, naming the allowed range, not
/// silently replaced (5000 threads took 21 s and 840 MB on two cores).
#[test]
fn a_bad_hiirl_threads_is_refused_with_its_range() {
    for bad in [
        "0",
        "-1",
        "abc",
        "1e3",
        "18446744073709551616",
        "5000",
        "99999",
        "",
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_hiirl"))
            .args(["info", "maps/grid12.ron"])
            .env("HIIRL_THREADS", bad)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .expect("run hiirl");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(
            err.contains("give an integer from 1 to 1024"),
            "{bad}: {err}"
        );
    }
    let ok = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args(["info", "maps/grid12.ron"])
        .env("HIIRL_THREADS", "2")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run hiirl");
    support::assert_ok(&ok);
}

/// L11, L1: `noisy:-0` is the teacher `noisy:0`, and a huge BETA prints short.
#[test]
fn teacher_names_are_canonical_and_short() {
    for (flag, name) in [
        ("noisy:-0", "noisy:0"),
        ("boltzmann:1e300", "boltzmann:1e300"),
    ] {
        let out = hiirl(&[
            "replay",
            "--map",
            "maps/grid12.ron",
            "--net",
            "tabular",
            "--rounds",
            "1",
            "--iters",
            "1",
            "--teacher",
            flag,
            "--json",
        ]);
        support::assert_ok(&out);
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        assert_eq!(v["teacher"], name, "{flag}");
    }
}

/// `info` warns about a star beside every least-cost route (a person's click off the path), and
/// says nothing about the bundled maps' stars, which lie on them.
#[test]
fn info_warns_about_a_star_off_the_route() {
    let off = hiirl(&[
        "info",
        "docs/results/robust-stars/maps/parking-off-path-stars.ron",
    ]);
    support::assert_ok(&off);
    let err = String::from_utf8_lossy(&off.stderr);
    assert!(
        err.contains("warning: subgoal (x 94, y 26, h 0) is not on a least-cost route from the start (through it costs 4 more)"),
        "{err}"
    );
    let on = hiirl(&["info", "maps/parking.ron"]);
    support::assert_ok(&on);
    assert!(
        on.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&on.stderr)
    );
}

/// `generate` writes a map `info` loads, the same for the same seed; bad arguments exit 2.
#[test]
fn generate_writes_loadable_deterministic_maps_and_refuses_bad_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.ron");
    let b = dir.path().join("b.ron");
    for (family, path) in [("gated", &a), ("gated", &b)] {
        let out = hiirl(&[
            "generate",
            family,
            "--seed",
            "7",
            "--size",
            "20x12",
            "--out",
            path.to_str().unwrap(),
        ]);
        support::assert_ok(&out);
    }
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    support::assert_ok(&hiirl(&["info", a.to_str().unwrap()]));
    let bad = hiirl(&[
        "generate", "open", "--seed", "1", "--size", "5x5", "--out", "x.ron",
    ]);
    assert_eq!(bad.status.code(), Some(2));
    let bad = hiirl(&["generate", "spiral", "--seed", "1", "--out", "x.ron"]);
    assert_eq!(bad.status.code(), Some(2));
}

/// A terrain session saved with `replay`, in a fresh folder: (the folder, the map's path).
fn terrain_save(name: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/terrain16.ron");
    let out = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args([
            "replay", "--net", "tabular", "--rounds", "1", "--iters", "2",
        ])
        .args(["--save", name, "--map"])
        .arg(&map)
        .current_dir(dir.path())
        .output()
        .expect("run hiirl");
    support::assert_ok(&out);
    (dir, map)
}

/// `hiirl sessions` heads its columns, counts rounds as `teach` does (`r/N`), and on a terrain
/// map gives the last test figure as a cost.
#[test]
fn sessions_has_a_header_and_gives_costs_on_terrain() {
    let (dir, _) = terrain_save("t");
    let out = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args(["sessions"])
        .current_dir(dir.path())
        .output()
        .expect("run hiirl");
    support::assert_ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 2, "{text}");
    for col in [
        "saved (UTC)",
        "file",
        "map",
        "method",
        "round",
        "demo steps",
        "last test",
    ] {
        assert!(lines[0].contains(col), "{col:?} in {text}");
    }
    let file = hiirl::store::read_session_file(&dir.path().join("saves/t.ron")).unwrap();
    let p = &file.protocol;
    let want = format!("{}/{}", p.round_shown(), p.config().rounds);
    assert!(lines[1].contains(&want), "{want:?} in {text}");
    let cost = p.curve().last().expect("a round").eval.mean_cost;
    assert!(lines[1].contains(&format!("cost {cost:.1}")), "{text}");
    assert!(!lines[1].contains("steps"), "{text}");
}

/// A save another process holds: `teach --load` offers a fresh session on the save's own map
/// (not grid12) and, answered no, exits 1 having started nothing; `replay --session` only reads
/// it and runs, and refuses a `--save` naming the same file. The save is never changed.
#[test]
fn a_held_save_offers_its_own_map_and_replay_session_still_reads_it() {
    use std::io::Write;
    let (dir, map) = terrain_save("x");
    let save = dir.path().join("saves/x.ron");
    let before = std::fs::read(&save).unwrap();
    let lock = hiirl::store::SessionLock::acquire(&save).unwrap();
    assert!(lock.is_some(), "the test holds the lock");
    let mut child = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args(["teach", "--load", "saves/x.ron"])
        .current_dir(dir.path())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(b"n\n").unwrap();
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!(
            "Start a fresh session on its map {} instead? [y/N]",
            map.display()
        )),
        "{err}"
    );
    assert!(!err.contains("grid12"), "{err}");
    let rerun = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args(["replay", "--session", "saves/x.ron", "--rounds", "1"])
        .current_dir(dir.path())
        .output()
        .expect("run hiirl");
    support::assert_ok(&rerun);
    let onto = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args(["replay", "--session", "saves/x.ron", "--save", "x"])
        .current_dir(dir.path())
        .output()
        .expect("run hiirl");
    let err = String::from_utf8_lossy(&onto.stderr);
    assert_eq!(onto.status.code(), Some(1), "{err}");
    assert!(err.contains("it is only read"), "{err}");
    assert_eq!(std::fs::read(&save).unwrap(), before, "the save changed");
    drop(lock);
}

// Issue 28, P3/M3: the verdicts read the whole curve, in one set of words.

/// By hand: the demonstration steps at the first point after which every point is within 5%
/// of `oracle`, and at the first point within it.
fn stable_and_first(curve: &[(usize, f64)], oracle: f64) -> (Option<usize>, Option<usize>) {
    let within = |c: f64| c <= oracle * 1.05;
    let mut stable = None;
    for (i, &(d, _)) in curve.iter().enumerate() {
        if curve[i..].iter().all(|&(_, c)| within(c)) {
            stable = Some(d);
            break;
        }
    }
    let first = curve.iter().find(|&&(_, c)| within(c)).map(|&(d, _)| d);
    (stable, first)
}

/// `replay`'s text on terrain16 shows what its `--json` shows, for seeds 1-5 of HI-IRL and
/// MaxEnt: the oracle's cost, a cost column, the final ratio and the steps to a *stable*
/// oracle (or "never", with the first touch named as such); never "reached the oracle" on
/// first touch.
#[test]
fn replay_text_gives_the_verdict_of_its_json_on_terrain() {
    for method in ["hiirl", "maxent"] {
        for seed in ["1", "2", "3", "4", "5"] {
            let args = [
                "replay",
                "--map",
                "maps/terrain16.ron",
                "--net",
                "tabular",
                "--method",
                method,
                "--seed",
                seed,
            ];
            let text = hiirl(&args);
            support::assert_ok(&text);
            let text = String::from_utf8_lossy(&text.stdout).into_owned();
            let json = hiirl(&[&args[..], &["--json"]].concat());
            support::assert_ok(&json);
            let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
            let oracle = v["oracle_cost"].as_f64().unwrap();
            let curve: Vec<(usize, f64)> = serde_json::from_value(v["cost_curve"].clone()).unwrap();
            let (stable, first) = stable_and_first(&curve, oracle);
            let (_, last) = *curve.last().unwrap();
            let at = format!("{method} seed {seed}:\n{text}");
            assert!(text.contains(&format!("oracle: cost {oracle:.1}")), "{at}");
            assert!(text.lines().any(|l| l.ends_with("test cost")), "{at}");
            for (i, (d, c)) in curve.iter().enumerate() {
                let row = text
                    .lines()
                    .find(|l| l.trim_start().starts_with(&format!("{i} ")));
                let row = row.unwrap_or_else(|| panic!("no round {i} in {at}"));
                assert!(
                    row.contains(&format!(" {d} ")) && row.ends_with(&format!(" {c:.1}")),
                    "{at}"
                );
            }
            assert!(
                text.contains(&format!(
                    "final ratio: {:.2} (test cost {last:.1} against the oracle's {oracle:.1}",
                    last / oracle
                )),
                "{at}"
            );
            assert_eq!(v["final_cost_ratio"].as_f64().unwrap(), last / oracle);
            assert_eq!(
                v["demo_steps_to_stable_oracle"]
                    .as_u64()
                    .map(|d| d as usize),
                stable
            );
            let want = match (stable, first) {
                (Some(d), _) => {
                    format!("steps to stable oracle: {d} (within 5% from there to the end)")
                }
                (None, Some(f)) => {
                    format!("steps to stable oracle: never (within 5% at {f} steps, then above it)")
                }
                (None, None) => "steps to stable oracle: never (no round within 5%)".into(),
            };
            assert!(text.contains(&want), "{want:?} in {at}");
            assert!(!text.contains("reached the oracle"), "{at}");
        }
    }
}

/// `replay --json` keeps each test start's final cost against its optimum (issue 29), in the
/// map's order, agreeing with the curve's last mean and the oracle; the text names exactly the
/// starts more than 5% above theirs.
#[test]
fn replay_keeps_each_test_starts_final_cost_against_its_optimum() {
    let world = hiirl::world::map_file::load_world("maps/terrain16.ron".as_ref()).unwrap();
    let optima = hiirl::teach::eval::oracle_cost(&world);
    for seed in ["1", "2"] {
        let args = [
            "replay",
            "--map",
            "maps/terrain16.ron",
            "--net",
            "tabular",
            "--seed",
            seed,
        ];
        let json = hiirl(&[&args[..], &["--json"]].concat());
        support::assert_ok(&json);
        let v: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
        let starts = v["test_start_costs"].as_array().expect("test_start_costs");
        assert_eq!(starts.len(), world.task.test_starts.len(), "{v}");
        let mut sum = 0.0;
        let mut off = Vec::new();
        for ((s, &id), &best) in starts.iter().zip(&world.task.test_starts).zip(&optima) {
            let cost = s["cost"].as_f64().unwrap();
            assert_eq!(s["start"], world.state_label(id));
            assert_eq!(s["optimum"].as_f64().unwrap(), best);
            assert!(cost >= best - 1e-9, "{s}");
            if cost > best * 1.05 {
                off.push(format!(
                    "{} cost {cost:.1} against {best:.1}",
                    world.state_label(id)
                ));
            }
            sum += cost;
        }
        let last = v["cost_curve"].as_array().unwrap().last().unwrap()[1]
            .as_f64()
            .unwrap();
        assert!((sum / starts.len() as f64 - last).abs() < 1e-9, "{v}");
        let text = hiirl(&args);
        let text = String::from_utf8_lossy(&text.stdout);
        let line = text
            .lines()
            .find(|l| l.starts_with("test starts more than 5% above"));
        match line {
            Some(l) => assert_eq!(
                l,
                format!(
                    "test starts more than 5% above their least cost: {}",
                    off.join("; ")
                )
            ),
            None => assert!(off.is_empty(), "{off:?} not named in {text}"),
        }
    }
}

/// `hiirl sessions` names the verdict of a save's curve so far as `replay` and summary.md do:
/// a "final ratio" and a "steps to stable oracle" column, with the figures of the save.
#[test]
fn sessions_gives_the_final_ratio_and_the_steps_to_a_stable_oracle() {
    let (dir, map) = terrain_save("v");
    let out = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args(["sessions"])
        .current_dir(dir.path())
        .output()
        .expect("run hiirl");
    support::assert_ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].ends_with("last test    final ratio  steps to stable oracle  minutes  waiting"),
        "{text}"
    );
    let world = hiirl::world::map_file::load_world(&map).unwrap();
    let oracle = hiirl::teach::eval::oracle_cost_mean(&world);
    let file = hiirl::store::read_session_file(&dir.path().join("saves/v.ron")).unwrap();
    let curve: Vec<(usize, f64)> = file
        .protocol
        .curve()
        .iter()
        .map(|p| (p.demo_steps, p.eval.mean_cost))
        .collect();
    let (stable, _) = stable_and_first(&curve, oracle);
    let (_, last) = *curve.last().expect("a round");
    let stable = stable.map_or("never".to_string(), |d| d.to_string());
    // A save `replay` made records no effort: its minutes and waiting are `-`.
    let cells: Vec<&str> = lines[1].split_whitespace().rev().skip(2).take(4).collect();
    assert!(lines[1].ends_with("-        -"), "{text}");
    let want = [
        stable,
        format!("{:.2}", last / oracle),
        format!("{last:.1}"),
        "cost".into(),
    ];
    assert_eq!(cells, want, "in\n{text}");
}

// ---- hB (issue 28): files and the CLI's small print ----

/// `hiirl generate` with `--out` in a fresh folder, `extra` flags after it.
fn generate_to(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["generate", "open", "--seed", "3", "--out"];
    args.push(out.to_str().unwrap());
    args.extend_from_slice(extra);
    hiirl(&args)
}

/// H2: `generate --out` refuses an existing map unless `--force`, and refuses links (dangling
/// or not), FIFOs and folders even with it, leaving each as it was.
#[cfg(unix)]
#[test]
fn generate_refuses_an_existing_path_unless_forced_and_writes_only_regular_files() {
    let dir = tempfile::tempdir().unwrap();
    let mine = dir.path().join("mine.ron");
    let grid12 = std::fs::read(concat!(env!("CARGO_MANIFEST_DIR"), "/maps/grid12.ron")).unwrap();
    std::fs::write(&mine, &grid12).unwrap();
    let out = generate_to(&mine, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("already exists; give --force"), "{err}");
    assert_eq!(
        std::fs::read(&mine).unwrap(),
        grid12,
        "the map was replaced"
    );
    support::assert_ok(&generate_to(&mine, &["--force"]));
    assert_ne!(std::fs::read(&mine).unwrap(), grid12);
    let victim = dir.path().join("victim.txt");
    std::fs::write(&victim, "precious").unwrap();
    let link = dir.path().join("link.ron");
    std::os::unix::fs::symlink(&victim, &link).unwrap();
    let dangling = dir.path().join("dangling.ron");
    std::os::unix::fs::symlink(dir.path().join("nowhere.ron"), &dangling).unwrap();
    let fifo = dir.path().join("fifo.ron");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    for (path, what) in [
        (&link, "a symbolic link"),
        (&dangling, "a symbolic link"),
        (&fifo, "a named pipe"),
    ] {
        for extra in [&[][..], &["--force"][..]] {
            let out = generate_to(path, extra);
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(1), "{err}");
            assert!(err.contains(&format!("is {what}")), "{err}");
            assert!(!err.contains("File exists"), "{err}");
        }
        assert!(std::fs::symlink_metadata(path).is_ok_and(|m| !m.is_file()));
    }
    assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
    assert!(!dir.path().join("nowhere.ron").exists());
}

/// M1: while one experiment runs, a second with the same `--out` is refused (naming the first's
/// PID), and once the first is killed its lock file no longer holds the folder.
#[test]
fn a_second_experiment_into_the_same_out_is_refused_while_the_first_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("r");
    let small = |out: &std::path::Path| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_hiirl"));
        c.args([
            "experiment",
            "--maps",
            "maps/grid12.ron",
            "--methods",
            "hiirl",
        ])
        .args([
            "--seeds", "1", "--rounds", "1", "--iters", "2", "--net", "tabular",
        ])
        .arg("--out")
        .arg(out)
        .current_dir(env!("CARGO_MANIFEST_DIR"));
        c
    };
    let mut first = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args([
            "experiment",
            "--maps",
            "maps/grid32.ron",
            "--methods",
            "hiirl",
        ])
        .args(["--seeds", "1", "--iters", "100000", "--jobs", "1", "--out"])
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let lock = out.join(".results.lock");
    let pid = first.id().to_string();
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&lock).unwrap_or_default() != pid {
        assert!(
            started.elapsed().as_secs() < 60,
            "the first never reserved {lock:?}"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let second = small(&out).output().unwrap();
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{err}");
    assert!(
        err.contains(&format!("another hiirl experiment (PID {pid}) is writing")),
        "{err}"
    );
    first.kill().unwrap();
    first.wait().unwrap();
    assert!(!out.join("results.json").exists());
    support::assert_ok(&small(&out).output().unwrap());
    assert!(out.join("results.json").exists());
}

/// Issue 28 LOW: `info` prints costs as a person reads them (`40.7`, not `40.70000000000001`)
/// and warns of stars listed in an order no least-cost route takes (grid12's, reversed).
#[test]
fn info_prints_short_costs_and_warns_of_stars_out_of_order() {
    let dir = tempfile::tempdir().unwrap();
    let root = env!("CARGO_MANIFEST_DIR");
    let terrain = std::fs::read_to_string(format!("{root}/maps/terrain16.ron")).unwrap();
    let cheap = dir.path().join("cheap.ron");
    std::fs::write(&cheap, terrain.replace("cost: 4.0", "cost: 0.1")).unwrap();
    let out = hiirl(&["info", cheap.to_str().unwrap()]);
    support::assert_ok(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("least cost:    40.7 (from the start)"),
        "{text}"
    );
    assert!(!text.contains("0000000"), "{text}");
    let grid = std::fs::read_to_string(format!("{root}/maps/grid12.ron")).unwrap();
    let reversed = dir.path().join("reversed.ron");
    let stars = "subgoals: [Cell(3, 6), Cell(6, 9), Cell(9, 10)]";
    assert!(grid.contains(stars));
    let back = "subgoals: [Cell(9, 10), Cell(6, 9), Cell(3, 6)]";
    std::fs::write(&reversed, grid.replace(stars, back)).unwrap();
    let out = hiirl(&["info", reversed.to_str().unwrap()]);
    support::assert_ok(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains(
            "warning: subgoals (9, 10) and (6, 9) are in an order no least-cost route takes"
        ),
        "{err}"
    );
    let out = hiirl(&["info", "maps/grid12.ron"]);
    assert!(!String::from_utf8_lossy(&out.stderr).contains("order"));
}

/// Issue 28 LOW: flags in their small print: a subnormal `--lr`, a non-canonical `--subgoals`
/// and a huge `--lambda-min` are refused with short numbers; a dangling `--out` link and a map
/// path that is not UTF-8 are named, not "File exists" or a lossy command.
#[cfg(unix)]
#[test]
fn experiment_flags_refuse_their_odd_values_clearly() {
    use std::os::unix::ffi::OsStrExt;
    let dir = tempfile::tempdir().unwrap();
    let base = [
        "experiment",
        "--maps",
        "maps/grid12.ron",
        "--methods",
        "hiirl",
    ];
    let run = |extra: &[&str]| {
        let mut a = base.to_vec();
        a.extend_from_slice(&["--net", "tabular", "--seeds", "1", "--rounds", "1"]);
        a.extend_from_slice(extra);
        hiirl(&a)
    };
    let out = run(&["--lr", "1e-320", "--out", "/nonexistent/x"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("not subnormal"), "{err}");
    for bad in ["every:3 ", "every:+3", "every: 3"] {
        let out = run(&["--subgoals", bad, "--out", "/nonexistent/x"]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{bad}: {err}");
        assert!(err.contains("at most 4294967295"), "{bad}: {err}");
    }
    let out = run(&["--lambda-min", "1e308", "--out", "/nonexistent/x"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("lambda_min = 1e308 is out of range"), "{err}");
    assert!(!err.contains("00000000"), "{err}");
    let link = dir.path().join("out");
    std::os::unix::fs::symlink(dir.path().join("gone"), &link).unwrap();
    let out = run(&["--iters", "2", "--out", link.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("is a symbolic link to") && err.contains("which does not exist"),
        "{err}"
    );
    assert!(!err.contains("File exists"), "{err}");
    let odd = dir.path().join(std::ffi::OsStr::from_bytes(b"g\xff.ron"));
    std::fs::copy(
        concat!(env!("CARGO_MANIFEST_DIR"), "/maps/grid12.ron"),
        &odd,
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args([
            "experiment",
            "--methods",
            "hiirl",
            "--net",
            "tabular",
            "--seeds",
            "1",
        ])
        .arg("--maps")
        .arg(&odd)
        .arg("--out")
        .arg(dir.path().join("res"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("is not UTF-8; rename the file"), "{err}");
    assert!(!dir.path().join("res").exists());
}

// ---- issue 28 (hA): saves: `teach --load`'s flags and offer, edited maps, unused answers.

/// `hiirl ARGS` in `dir`, stdin empty.
fn hiirl_at(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args(args)
        .current_dir(dir)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("run hiirl")
}

/// M5: `teach --load` goes on with the save's method, net, seed and teacher, so those flags are
/// refused by name (as `replay --load` refuses them), not silently dropped.
#[test]
fn teach_load_refuses_the_run_flags_the_save_decides() {
    let (dir, _) = terrain_save("x");
    for flag in [
        &["--method", "maxent"][..],
        &["--net", "tabular"],
        &["--seed", "4"],
        &["--teacher", "noisy:0.1", "--auto"],
    ] {
        let mut args = vec!["teach", "--load", "saves/x.ron"];
        args.extend_from_slice(flag);
        let out = hiirl_at(dir.path(), &args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{flag:?}: {err}");
        assert!(
            err.contains("the argument '--load <PATH>' cannot be used with")
                && err.contains(flag[0]),
            "{flag:?}: {err}"
        );
    }
}

/// P1: a save refused for its settings still names its map: the fresh session `teach --load`
/// offers is on that map, not on grid12.
#[test]
fn a_save_refused_for_its_settings_offers_its_own_map() {
    use std::io::Write;
    let (dir, map) = terrain_save("x");
    let save = dir.path().join("saves/x.ron");
    let text = std::fs::read_to_string(&save).unwrap();
    let bad = text.replacen("iters: 2,", "iters: 0,", 1);
    assert_ne!(bad, text);
    std::fs::write(&save, &bad).unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args(["teach", "--load", "saves/x.ron"])
        .current_dir(dir.path())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    child.stdin.take().unwrap().write_all(b"n\n").unwrap();
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let want = format!(
        "Start a fresh session on its map {} instead?",
        map.display()
    );
    assert!(err.contains(&want), "{err}");
    assert!(!err.contains("grid12"), "{err}");
    assert_eq!(
        std::fs::read_to_string(&save).unwrap(),
        bad,
        "the save changed"
    );
}

/// M2, the issue's script: a comment added to the map, then a wall taken out, strands no
/// session: `replay --session` and `--load` go on (with the file, then with the map as taught)
/// and say which, and so does `hiirl sessions`.
#[test]
fn an_edited_map_strands_no_session_and_each_command_says_which_map() {
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join("m.ron");
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron"),
        &map,
    )
    .unwrap();
    let made = hiirl_at(
        dir.path(),
        &[
            "replay", "--map", "m.ron", "--net", "tabular", "--rounds", "2", "--iters", "2",
            "--save", "s",
        ],
    );
    support::assert_ok(&made);
    let taught = std::fs::read_to_string(&map).unwrap();
    std::fs::write(&map, format!("{taught}// a comment\n")).unwrap();
    let rerun = hiirl_at(dir.path(), &["replay", "--session", "saves/s.ron"]);
    support::assert_ok(&rerun);
    let err = String::from_utf8_lossy(&rerun.stderr);
    assert!(err.contains("only in comments"), "{err}");
    let walls = "\"#...#.#....#\", // 4";
    std::fs::write(&map, taught.replacen(walls, "\"#.....#....#\", // 4", 1)).unwrap();
    for args in [
        &["replay", "--session", "saves/s.ron"][..],
        &["replay", "--load", "saves/s.ron", "--rounds", "0"],
    ] {
        let out = hiirl_at(dir.path(), args);
        support::assert_ok(&out);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("m.ron has changed since the session was saved: going on with the map as it was taught"),
            "{args:?}: {err}"
        );
    }
    let listed = hiirl_at(dir.path(), &["sessions"]);
    support::assert_ok(&listed);
    let text = String::from_utf8_lossy(&listed.stdout);
    assert!(!text.contains("DAMAGED"), "{text}");
    assert!(
        text.contains("going on with the map as it was taught"),
        "{text}"
    );
}

/// The first element of the RON list opening at `opening`, with its trailing comma.
fn first_of_list(text: &str, opening: &str) -> String {
    let start = text.find(opening).expect("the list") + opening.len();
    let body = &text[start..];
    let from = body.find('(').expect("an element");
    let mut depth = 0i32;
    for (i, c) in body[from..].char_indices() {
        depth += match c {
            '(' | '[' => 1,
            ')' | ']' => -1,
            _ => 0,
        };
        if depth == 0 {
            return format!("{},", &body[from..=from + i]);
        }
    }
    panic!("the element does not end")
}

/// M4: a recorded answer the rerun never gives (a demonstration no need of the protocol asks
/// for) is reported, with an error, not dropped with exit 0.
#[test]
fn replay_session_reports_recorded_answers_it_never_gave() {
    let dir = tempfile::tempdir().unwrap();
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron");
    let made = hiirl_at(
        dir.path(),
        &[
            "replay",
            "--map",
            map.to_str().unwrap(),
            "--net",
            "tabular",
            "--protocol-rounds",
            "2",
            "--iters",
            "2",
            "--save",
            "s",
        ],
    );
    support::assert_ok(&made);
    let save = dir.path().join("saves/s.ron");
    let text = std::fs::read_to_string(&save).unwrap();
    let ok = hiirl_at(dir.path(), &["replay", "--session", "saves/s.ron"]);
    support::assert_ok(&ok);
    // One demonstration more at the end of D: a copy of the first, asked for by nothing.
    let first = first_of_list(&text, "demos: [");
    let n = hiirl::store::read_session_file(&save)
        .unwrap()
        .protocol
        .demos()
        .len();
    let spare = {
        let start = text.find("demos: [").unwrap() + "demos: [".len();
        let mut depth = 1i32;
        let close = start
            + text[start..]
                .char_indices()
                .find(|&(_, c)| {
                    depth += match c {
                        '(' | '[' => 1,
                        ')' | ']' => -1,
                        _ => 0,
                    };
                    depth == 0
                })
                .expect("the list ends")
                .0;
        format!("{}{first}\n{}", &text[..close], &text[close..])
    };
    std::fs::write(&save, &spare).unwrap();
    let file = hiirl::store::read_session_file(&save).expect("the save still reads");
    assert_eq!(file.protocol.demos().len(), n + 1);
    let out = hiirl_at(dir.path(), &["replay", "--session", "saves/s.ron"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("without giving"), "{err}");
    assert!(err.contains("does not reproduce the session"), "{err}");
}

/// Issue 30, 3: a tabular session rerun against a changed learner (`--net map-fcn`, more rounds)
/// runs to the end, reusing the recorded answers for the pieces it asks again and the automated
/// expert for the rest; with its own learner it gives every recorded answer and none automated.
#[test]
fn replay_session_with_a_changed_learner_reuses_recorded_answers() {
    let dir = tempfile::tempdir().unwrap();
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron");
    let made = hiirl_at(
        dir.path(),
        &[
            "replay",
            "--map",
            map.to_str().unwrap(),
            "--net",
            "tabular",
            "--protocol-rounds",
            "3",
            "--iters",
            "3",
            "--save",
            "s",
        ],
    );
    support::assert_ok(&made);
    let file = hiirl::store::read_session_file(&dir.path().join("saves/s.ron")).unwrap();
    let demos = file.protocol.demos();
    let steps: usize = demos.iter().map(|d| d.traj.len()).sum();
    let answers = |args: &[&str]| {
        let out = hiirl_at(dir.path(), args);
        support::assert_ok(&out);
        let doc: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
        let n = |k: &str| doc["answers"][k].as_u64().expect(k) as usize;
        let counts = [
            n("recorded"),
            n("automated"),
            n("recorded_steps"),
            n("automated_steps"),
        ];
        (doc, counts)
    };
    let (own, counts) = answers(&["replay", "--session", "saves/s.ron", "--json"]);
    assert_eq!(counts, [demos.len(), 0, steps, 0], "{own}");
    assert_eq!(own["net"], "tabular");
    let changed = [
        "replay",
        "--session",
        "saves/s.ron",
        "--net",
        "map-fcn",
        "--protocol-rounds",
        "4",
        "--iters",
        "3",
    ];
    let (doc, [rec, auto, rec_steps, auto_steps]) = answers(&[&changed[..], &["--json"]].concat());
    assert_eq!(doc["net"], "map-fcn");
    assert_eq!(doc["rounds"], 5, "ran to the end: {doc}");
    assert!(rec >= 1 && rec <= demos.len(), "{doc}");
    assert!(auto >= 1, "the new learner asked for something new: {doc}");
    assert!(rec_steps > 0 && auto_steps > 0, "{doc}");
    assert_eq!(doc["answers"]["unused"], demos.len() - rec);
    let curve_steps = doc["curve"].as_array().unwrap().last().unwrap()[0]
        .as_u64()
        .unwrap();
    assert_eq!(curve_steps as usize, rec_steps + auto_steps, "{doc}");
    let text = hiirl_at(dir.path(), &changed);
    support::assert_ok(&text);
    let line = format!(
        "answers: {rec} recorded ({rec_steps} steps), {auto} automated ({auto_steps} steps)"
    );
    assert!(
        String::from_utf8_lossy(&text.stdout).contains(&line),
        "{line}"
    );
}
