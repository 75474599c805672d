//! Smoke runs of `hiirl replay` and `hiirl experiment` on grid12: outputs exist, parse, and
//! HI-IRL reaches the oracle.

use crate::support::{self, assert_not_says, assert_says};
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
    assert_says(&summary, "| HI-IRL |");
    // Which machine and build made the figures (map-fcn's repeat bit for bit only on its kind).
    let here = hiirl::cpu::MadeOn::here();
    assert_eq!(results["made_on"][0]["cpu"], here.cpu.as_str(), "{results}");
    assert_eq!(results["made_on"][0]["hiirl"], here.hiirl.as_str());
    assert_says(&summary, &format!("Made on: {here}."));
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
    assert_says(&err, "invalid value 'dagger' for '--method");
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
    assert_says(
        &err,
        &format!("cannot create the output folder {}", out.display()),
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
    assert_says(&summary, "Teacher: `boltzmann:2`");
}

/// The flags of the small experiments that shard tests split: grid12, tabular, one round.
const SMALL: [&str; 10] = [
    "--net",
    "tabular",
    "--methods",
    "hiirl",
    "--seeds",
    "2",
    "--rounds",
    "1",
    "--iters",
    "1",
];

/// Run `hiirl experiment --maps MAP FLAGS --shard K/N --out OUT` and check that it succeeded.
fn shard(map: &std::path::Path, flags: &[&str], slice: &str, out: &std::path::Path) {
    let run = hiirl()
        .arg("experiment")
        .arg("--maps")
        .arg(map)
        .args(flags)
        .args(["--shard", slice, "--out"])
        .arg(out)
        .output()
        .unwrap();
    support::assert_ok(&run);
}

/// `hiirl experiment merge DIRS --out OUT`, expected to be refused with `message` on stderr and
/// nothing written; the whole message.
fn refused_merge(dirs: &[std::path::PathBuf], message: &str) -> String {
    let out = dirs[0].parent().unwrap().join("merged");
    let run = support::merge(dirs, &out);
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "merge succeeded");
    assert_says(&err, message);
    assert!(!out.exists(), "a refused merge wrote {}", out.display());
    err.into_owned()
}

/// grid12 copied to `dir` (so a test can edit it), and its path.
fn own_grid12(dir: &std::path::Path) -> std::path::PathBuf {
    let path = dir.join("grid12.ron");
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron"),
        &path,
    )
    .unwrap();
    path
}

/// Append a comment to a map file: the same map, other bytes.
fn touch_map(path: &std::path::Path) {
    let mut text = std::fs::read_to_string(path).unwrap();
    text.push_str("// edited\n");
    std::fs::write(path, text).unwrap();
}

/// results.json's runs without their wall times, as text (floats printed exactly, so equal text
/// is bit-identical values).
fn runs_without_seconds(dir: &std::path::Path) -> String {
    let mut runs = support::results_json(dir)["runs"].clone();
    for r in runs.as_array_mut().unwrap() {
        assert!(r["seconds"].is_f64(), "{r}");
        r.as_object_mut().unwrap().remove("seconds");
    }
    serde_json::to_string_pretty(&runs).unwrap()
}

/// summary.md without what differs between a run and a merge by design: the command line,
/// the wall-time line and the mean run time column.
fn summary_tables(dir: &std::path::Path) -> String {
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    md.lines()
        .filter(|l| {
            !l.starts_with("Command: ")
                && !l.starts_with("Wall time")
                && !l.starts_with("Merged from")
        })
        .map(|l| match l.strip_suffix(" s |") {
            Some(row) => row.rsplit_once('|').map_or(l, |(cells, _)| cells),
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn three_shards_merged_equal_one_unsharded_run() {
    // terrain16 with a tabular reward: curves that differ between methods and seeds, so a run
    // put in the wrong place or run with the wrong seed shows.
    let dir = tempfile::tempdir().unwrap();
    let map = std::path::Path::new("maps/terrain16.ron");
    let flags = [
        "--net",
        "tabular",
        "--methods",
        "hiirl,wr",
        "--seeds",
        "2",
        "--rounds",
        "3",
        "--iters",
        "10",
    ];
    let full = dir.path().join("full");
    let run = hiirl()
        .args(["experiment", "--maps", "maps/terrain16.ron"])
        .args(flags)
        .arg("--out")
        .arg(&full)
        .output()
        .unwrap();
    support::assert_ok(&run);
    // Shards 0 and 1 share a folder, shard 2 has its own.
    let (ab, c) = (dir.path().join("ab"), dir.path().join("c"));
    shard(map, &flags, "0/3", &ab);
    shard(map, &flags, "1/3", &ab);
    shard(map, &flags, "2/3", &c);
    let held = |path: std::path::PathBuf| {
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        v["indices"].clone()
    };
    // Round-robin: runs i with i % 3 == K.
    assert_eq!(
        held(ab.join("shard-0-of-3.json")),
        serde_json::json!([0, 3])
    );
    assert_eq!(held(ab.join("shard-1-of-3.json")), serde_json::json!([1]));
    assert_eq!(held(c.join("shard-2-of-3.json")), serde_json::json!([2]));
    let merged = dir.path().join("merged");
    let run = support::merge(&[&ab, &c], &merged);
    support::assert_ok(&run);
    let runs = support::results_json(&full)["runs"].clone();
    let curves: Vec<_> = runs
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["cost_curve"].clone())
        .collect();
    assert_eq!(curves.len(), 4);
    assert!(
        curves.iter().any(|c| c != &curves[0]),
        "every run has the same curve: the comparison would prove little"
    );
    assert_eq!(runs_without_seconds(&merged), runs_without_seconds(&full));
    assert_eq!(summary_tables(&merged), summary_tables(&full));
    for fig in ["terrain16.svg", "terrain16.png"] {
        assert_eq!(
            std::fs::read(merged.join(fig)).unwrap(),
            std::fs::read(full.join(fig)).unwrap(),
            "{fig}"
        );
    }
    let doc = support::results_json(&merged);
    assert_eq!(doc["merged_from"].as_array().unwrap().len(), 3);
    // Three shards of one machine: one made_on entry, this machine's.
    assert_eq!(
        doc["made_on"],
        serde_json::json!([hiirl::cpu::MadeOn::here()])
    );
    assert_eq!(
        doc["command"],
        format!(
            "hiirl experiment --maps maps/terrain16.ron --methods hiirl,wr --net tabular --seeds 2 --rounds 3 --iters 10 --act optimal --ask ambiguous --out {}",
            merged.display()
        )
    );
}

#[test]
fn merging_with_a_shard_missing_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let map = std::path::Path::new("maps/grid12.ron");
    let (a, c) = (dir.path().join("a"), dir.path().join("c"));
    shard(map, &SMALL, "0/3", &a);
    shard(map, &SMALL, "2/3", &c);
    refused_merge(
        &[a, c],
        "shards missing: 1/3 (a merge needs all 3 slices; given: 0/3, 2/3)",
    );
}

#[test]
fn merging_a_shard_twice_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let map = std::path::Path::new("maps/grid12.ron");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    shard(map, &SMALL, "0/2", &a);
    shard(map, &SMALL, "1/2", &b);
    // Shard 0/2 in a second folder too, as a rerun would leave it.
    let again = dir.path().join("again");
    shard(map, &SMALL, "0/2", &again);
    refused_merge(&[a, b, again], "shard 0/2 is given twice: ");
}

#[test]
fn merging_shards_of_different_commands_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let map = std::path::Path::new("maps/grid12.ron");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    shard(map, &SMALL, "0/2", &a);
    let mut three = SMALL;
    three[5] = "3";
    shard(map, &three, "1/2", &b);
    let err = refused_merge(&[a, b], "shards of different commands: ");
    assert_says(&err, "ran --seeds 2, but");
    assert_says(&err, "ran --seeds 3");
}

#[test]
fn merging_shards_of_different_n_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let map = std::path::Path::new("maps/grid12.ron");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    shard(map, &SMALL, "0/2", &a);
    shard(map, &SMALL, "1/3", &b);
    refused_merge(&[a, b], "(N mismatch): ");
}

#[test]
fn merging_after_a_map_changed_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let map = own_grid12(dir.path());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    shard(&map, &SMALL, "0/2", &a);
    shard(&map, &SMALL, "1/2", &b);
    touch_map(&map);
    refused_merge(
        &[a, b],
        &format!(
            "map `grid12` ({}) has changed since the shards ran",
            map.display()
        ),
    );
}

#[test]
fn merging_shards_that_ran_on_different_maps_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let map = own_grid12(dir.path());
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    shard(&map, &SMALL, "0/2", &a);
    touch_map(&map);
    shard(&map, &SMALL, "1/2", &b);
    refused_merge(
        &[a, b],
        &format!("map `grid12` ({}) differs between shards: ", map.display()),
    );
}

#[test]
fn merging_a_shard_with_runs_missing_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let map = std::path::Path::new("maps/grid12.ron");
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    shard(map, &SMALL, "0/2", &a);
    shard(map, &SMALL, "1/2", &b);
    // A shard whose run failed holds fewer runs than its slice lists.
    let file = b.join("shard-1-of-2.json");
    edited_shard(&file, &file, |v| {
        v["runs"] = serde_json::json!([]);
        v["failed"] = serde_json::json!(["grid12 hiirl seed 2: out of memory"]);
    });
    refused_merge(
        &[a, b],
        "is incomplete: runs 1 of its slice are missing (failed: grid12 hiirl seed 2: out of memory)",
    );
}

/// The one list of the run settings: every field of `Overrides` (all set here; a new field
/// breaks this literal until it is set too) gives a flag that the printed command holds and
/// that parses back to it, tells two shard identities apart, and reaches the saved configs.
#[test]
fn every_run_setting_reaches_the_shard_identity_the_command_and_the_save() {
    use clap::{Args, FromArgMatches};
    use hiirl::irl::net::NetKind;
    use hiirl::irl::Solver;
    use hiirl::store::{configs_of, read_session_file, save, MapSource};
    use hiirl::teach::driver::Run;
    use hiirl::teach::experiment::Overrides;
    use hiirl::teach::protocol::ProtocolVariant;
    use hiirl::teach::shard::{load_map, Identity};
    use hiirl::teach::{AttemptStarts, Method, SubgoalSource, TeacherKind};
    let every = Overrides {
        rounds: Some(3),
        step_thr: Some(7),
        iters: Some(5),
        lambda: Some(2.5),
        lambda_min: Some(1e-3),
        lr: Some(0.02),
        attempt_starts: Some(AttemptStarts::All),
        subgoals: Some(SubgoalSource::Every(4)),
        solver: Some(Solver::Reference),
        protocol: Some(ProtocolVariant::WholeFirst),
        // Each the other way from the default (optimal, ambiguous), so that it shows.
        act: Some(hiirl::irl::optimal::Act::Soft),
        ask: Some(hiirl::teach::Ask::Struggles),
        volunteer: Some(2),
    };
    let values = every.values();
    assert!(values.iter().all(|(_, v)| v.is_some()), "{values:?}");
    let alone = every.each();
    assert_eq!(alone.len(), values.len(), "one Overrides per field");
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron");
    let (world, record) = load_map(&map).unwrap();
    let identity = |over: Overrides| Identity {
        hiirl: "test".into(),
        maps: vec![record.clone()],
        methods: vec![Method::HiIrl],
        net: NetKind::Tabular,
        seeds: 1,
        teacher: TeacherKind::Expert,
        overrides: over,
        runs: 1,
    };
    let base = identity(Overrides::default());
    let net = NetKind::Tabular;
    let defaults = Overrides::default().configs(&world, net).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let source = MapSource::read(&map).unwrap();
    for (one, (id, value)) in alone.iter().zip(&values) {
        let flags = one.flags();
        assert_eq!(flags.len(), 1, "{id}: {flags:?}");
        let command = identity(*one).command(std::path::Path::new("res"));
        assert!(command.contains(&flags[0]), "{id}: {command}");
        assert!(
            flags[0].ends_with(value.as_deref().unwrap()),
            "{id}: {flags:?}"
        );
        // The printed flag gives the setting back.
        let words: Vec<&str> = flags[0].split(' ').collect();
        let cmd = Overrides::augment_args(clap::Command::new("hiirl"));
        let matches = cmd
            .try_get_matches_from(std::iter::once("hiirl").chain(words))
            .unwrap_or_else(|e| panic!("{id}: {e}"));
        assert_eq!(Overrides::from_arg_matches(&matches).unwrap(), *one, "{id}");
        // Two shards that differ in it are two experiments.
        let diff = base.difference(&identity(*one));
        assert!(diff.is_some_and(|(_, b)| b.contains(&flags[0])), "{id}");
        // It reaches the save.
        let configs = one.configs(&world, net).unwrap();
        assert_ne!(configs, defaults, "{id} changes no config");
        let run = Run::new(&world, Method::HiIrl, configs.0, configs.1, 1).unwrap();
        let path = dir.path().join(format!("{id}.ron"));
        save(&path, &source, &run, &mut None).unwrap();
        assert_eq!(
            configs_of(&read_session_file(&path).unwrap()),
            configs,
            "{id}"
        );
    }
}

/// H3: shards run with different `--subgoals` or `--solver` are two experiments, and the
/// merged command keeps both flags.
#[test]
fn merging_shards_of_different_subgoals_or_solver_is_refused_and_the_command_keeps_them() {
    let dir = tempfile::tempdir().unwrap();
    let map = std::path::Path::new("maps/grid12.ron");
    let with = |extra: &[&'static str]| {
        let mut f = SMALL.to_vec();
        f.extend_from_slice(extra);
        f
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    shard(map, &with(&["--solver", "reference"]), "0/2", &a);
    shard(map, &with(&["--subgoals", "suggested-changes"]), "1/2", &b);
    let err = refused_merge(&[a, b], "shards of different commands: ");
    assert_says(&err, "--solver reference");
    let both = with(&["--subgoals", "suggested-changes", "--solver", "reference"]);
    let (c, d) = (dir.path().join("c"), dir.path().join("d"));
    shard(map, &both, "0/2", &c);
    shard(map, &both, "1/2", &d);
    let res = dir.path().join("res");
    let run = support::merge(&[&c, &d], &res);
    support::assert_ok(&run);
    let command = support::results_json(&res)["command"]
        .as_str()
        .unwrap()
        .to_string();
    assert_says(&command, "--subgoals suggested-changes");
    assert_says(&command, "--solver reference");
}

/// `hiirl experiment merge ARGS --out OUT` (in `dir`), killed and failed if it takes 10 s.
fn merge_promptly(dir: &std::path::Path, args: &[&std::path::Path]) -> std::process::Output {
    use std::time::{Duration, Instant};
    let mut child = hiirl()
        .current_dir(dir)
        .args(["experiment", "merge"])
        .args(args)
        .args(["--out", "merged"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > Duration::from_secs(10) {
            let _ = child.kill();
            panic!("merge {args:?} did not answer within 10 s");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().unwrap();
    assert!(
        !dir.join("merged").exists(),
        "a refused merge wrote results"
    );
    out
}

/// The shard file at `path`, changed by `edit` and sealed again (as a careful forger would).
fn edited_shard(
    from: &std::path::Path,
    to: &std::path::Path,
    edit: impl Fn(&mut serde_json::Value),
) {
    use hiirl::teach::shard::ShardFile;
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(from).unwrap()).unwrap();
    edit(&mut v);
    let text = match serde_json::from_value::<ShardFile>(v.clone()) {
        Ok(s) => serde_json::to_string(&s.seal()).unwrap(),
        // Numbers a ShardFile cannot hold: checked at parse, whatever the checksum.
        Err(_) => v.to_string(),
    };
    std::fs::create_dir_all(to.parent().unwrap()).unwrap();
    std::fs::write(to, text).unwrap();
}

/// H7, H8, L3: shards are read as maps are (a FIFO, a device, an oversized file refused at
/// once), every number is range-checked before anything is sized by it, and an edited shard
/// is refused; each with a message naming the file and what is wrong.
#[test]
fn merge_refuses_fifos_devices_huge_numbers_and_edited_shards_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let map = own_grid12(d);
    let ok = d.join("ok");
    let mut flags = SMALL.to_vec();
    flags[3] = "hiirl,maxent";
    flags[5] = "1";
    shard(&map, &flags, "0/2", &ok);
    shard(&map, &flags, "1/2", &ok);
    let (s0, s1) = (ok.join("shard-0-of-2.json"), ok.join("shard-1-of-2.json"));
    let refused = |args: &[&std::path::Path], want: &str| {
        let out = merge_promptly(d, args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?}: merged");
        assert!(err.contains(want), "{args:?}: {err}");
        assert_not_says(&err, "panicked");
        assert!(err.len() < 2000, "{} bytes of message", err.len());
    };
    // A FIFO named as a shard, with no writer.
    let fifo = d.join("fifo");
    std::fs::create_dir(&fifo).unwrap();
    std::fs::copy(&s1, fifo.join("shard-1-of-2.json")).unwrap();
    let name = std::ffi::CString::new(fifo.join("shard-0-of-2.json").to_str().unwrap()).unwrap();
    // SAFETY: mkfifo on a NUL-terminated path this test owns.
    assert_eq!(unsafe { libc::mkfifo(name.as_ptr(), 0o600) }, 0);
    refused(&[&fifo], "is a pipe that gave no data");
    refused(
        &[std::path::Path::new("/dev/zero")],
        "a device or socket, not a file",
    );
    // An oversized file (sparse: no disk used).
    let big = d.join("big.json");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(100 << 20)
        .unwrap();
    refused(&[&big], "larger than the limit of");
    // Huge or out-of-range numbers, sealed so that only the range checks can refuse them.
    let cases: [(&str, serde_json::Value, &str); 6] = [
        (
            "shard/n",
            1_000_000_000_000u64.into(),
            "is not K/N with 0 <= K < N <= 100000",
        ),
        ("shard/n", u64::MAX.into(), "is not K/N"),
        ("shard/n", 0.into(), "is not K/N"),
        (
            "identity/seeds",
            1_000_000_000_000u64.into(),
            "seeds = 1000000000000 is out of range",
        ),
        (
            "identity/runs",
            1_000_000_000_000u64.into(),
            "runs = 1000000000000 is not its 1 maps x 2 methods x 1 seeds",
        ),
        ("shard/k", 3.into(), "slice `3/2` is not K/N"),
    ];
    for (i, (field, value, want)) in cases.iter().enumerate() {
        let bad = d.join(format!("bad{i}"));
        for s in [&s0, &s1] {
            let to = bad.join(s.file_name().unwrap());
            edited_shard(s, &to, |v| {
                let (a, b) = field.split_once('/').unwrap();
                v[a][b] = value.clone();
            });
        }
        refused(&[&bad], want);
    }
    // H8: slice 3/2 standing in for the missing 1/2, its lists emptied to match.
    let h8 = d.join("h8");
    std::fs::create_dir(&h8).unwrap();
    std::fs::copy(&s0, h8.join("shard-0-of-2.json")).unwrap();
    edited_shard(&s0, &h8.join("shard-1-of-2.json"), |v| {
        v["shard"]["k"] = 3.into();
        v["indices"] = serde_json::json!([]);
        v["runs"] = serde_json::json!([]);
    });
    refused(&[&h8], "slice `3/2` is not K/N");
    // An edit that keeps the JSON valid but is not sealed again.
    let edited = d.join("edited");
    std::fs::create_dir(&edited).unwrap();
    std::fs::copy(&s1, edited.join("shard-1-of-2.json")).unwrap();
    let text = std::fs::read_to_string(&s0).unwrap();
    let text = text.replacen("\"seed\": 1", "\"seed\": 7", 1);
    std::fs::write(edited.join("shard-0-of-2.json"), text).unwrap();
    refused(&[&edited], "its checksum does not match its content");
    // L3: results.json given as a shard says what it is.
    let res = d.join("res");
    let run = support::merge(&[&ok], &res);
    support::assert_ok(&run);
    refused(
        &[&res.join("results.json")],
        "it has no `format: hiirl-experiment-shard` field",
    );
}

/// H5: an argument that is not UTF-8 (here `--out`) does not throw away the finished runs.
#[test]
fn an_out_folder_that_is_not_utf8_gets_the_results() {
    use std::os::unix::ffi::OsStrExt;
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join(std::ffi::OsStr::from_bytes(b"res\xff"));
    let run = hiirl()
        .args([
            "experiment",
            "--maps",
            "maps/grid12.ron",
            "--methods",
            "hiirl",
        ])
        .args([
            "--net", "tabular", "--seeds", "1", "--rounds", "1", "--iters", "2", "--jobs", "1",
        ])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    support::assert_ok(&run);
    let command = support::results_json(&out)["command"]
        .as_str()
        .unwrap()
        .to_string();
    assert_says(&command, "--out");
    assert_says(&command, "res\u{FFFD}");
    assert!(out.join("summary.md").exists());
}

/// M8, M4: a shard refuses, before any run, a map it could not name to the merge: a pipe, or a
/// path that is not UTF-8.
#[test]
fn a_shard_refuses_a_pipe_map_and_a_path_that_is_not_utf8_up_front() {
    use std::io::Write;
    use std::os::unix::ffi::OsStrExt;
    let dir = tempfile::tempdir().unwrap();
    let text =
        std::fs::read(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron"))
            .unwrap();
    let mut child = hiirl()
        .current_dir(dir.path())
        .args([
            "experiment",
            "--maps",
            "/dev/stdin",
            "--methods",
            "hiirl",
            "--net",
            "tabular",
        ])
        .args([
            "--seeds", "1", "--rounds", "1", "--iters", "2", "--shard", "0/1", "--out", "sh",
        ])
        .stdin(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let _ = child.stdin.take().unwrap().write_all(&text);
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert_says(&err, "/dev/stdin: not a regular file (a pipe?)");
    assert!(!dir.path().join("sh").exists());
    let odd = dir.path().join(std::ffi::OsStr::from_bytes(b"g\xff.ron"));
    std::fs::write(&odd, &text).unwrap();
    let out = hiirl()
        .current_dir(dir.path())
        .args([
            "experiment",
            "--methods",
            "hiirl",
            "--net",
            "tabular",
            "--seeds",
            "1",
        ])
        .args([
            "--rounds", "1", "--iters", "2", "--shard", "0/1", "--out", "sh", "--maps",
        ])
        .arg(&odd)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert_says(&err, "is not UTF-8; rename the file");
}

/// L6: `merge --out` and `experiment --out` onto a folder that holds results refuse before
/// anything runs or is written, so another experiment's results and figures are not mixed in.
#[test]
fn an_out_folder_with_results_is_not_overwritten() {
    let dir = tempfile::tempdir().unwrap();
    let map = std::path::Path::new("maps/grid12.ron");
    let sh = dir.path().join("sh");
    shard(map, &SMALL, "0/1", &sh);
    let res = dir.path().join("res");
    std::fs::create_dir(&res).unwrap();
    std::fs::write(res.join("terrain16.svg"), "<svg/>").unwrap();
    let merge = || support::merge(&[&sh], &res);
    let out = merge();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert_says(&err, "already holds results (terrain16.svg)");
    assert!(!res.join("results.json").exists());
    std::fs::remove_file(res.join("terrain16.svg")).unwrap();
    support::assert_ok(&merge());
    let before = std::fs::read(res.join("results.json")).unwrap();
    let again = merge();
    assert!(!again.status.success());
    let run = hiirl()
        .args(["experiment", "--maps", "maps/grid12.ron"])
        .args(SMALL)
        .arg("--out")
        .arg(&res)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert!(!run.status.success(), "{err}");
    assert_says(&err, "already holds results (grid12.png and 3 more)");
    assert_eq!(std::fs::read(res.join("results.json")).unwrap(), before);
}

/// Issue 31: the recorded command reruns from where it ran. Run in a folder, with a map and the
/// output folder given by absolute paths under it, it names them relative to that folder, and
/// no temporary folder of this machine.
#[test]
fn an_experiment_records_its_paths_relative_to_where_it_ran() {
    let dir = tempfile::tempdir().unwrap();
    let maps = dir.path().join("maps");
    std::fs::create_dir(&maps).unwrap();
    let map = own_grid12(&maps);
    let out = dir.path().join("out").join("small");
    let run = hiirl()
        .current_dir(dir.path())
        .args(["experiment", "--maps"])
        .arg(&map)
        .args(SMALL)
        .args(["--jobs", "1", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    support::assert_ok(&run);
    let command = support::results_json(&out)["command"]
        .as_str()
        .unwrap()
        .to_string();
    assert_says(
        &command,
        " experiment --maps maps/grid12.ron --net tabular ",
    );
    // SMALL gives the net; the learner choices left to the defaults follow the words given.
    assert!(
        command.ends_with(" --out out/small --act optimal --ask ambiguous"),
        "{command}"
    );
    let temp = dir.path().to_str().unwrap();
    assert_not_says(&command, temp);
    let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
    assert_says(&summary, &format!("Command: `{command}`"));
}

/// Issue 31: a record names the learner choices its command left to the defaults (the net, how
/// the agent acts, what it asks), as the runs used them, after the words given, so that it
/// reruns as it ran after the defaults change; a choice the command gives is not named again.
#[test]
fn an_experiment_records_the_learner_choices_it_left_to_the_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&[&str], &str); 3] = [
        (&[], " --net tabular --act optimal --ask ambiguous"),
        (
            &["--protocol", "paper"],
            " --net tabular --act soft --ask struggles",
        ),
        (
            &["--net", "tabular", "--act", "soft", "--ask", "ambiguous"],
            "",
        ),
    ];
    for (i, (given, named)) in cases.into_iter().enumerate() {
        let out = dir.path().join(i.to_string());
        let run = hiirl()
            .args([
                "experiment",
                "--maps",
                "maps/chain.ron",
                "--methods",
                "hiirl",
            ])
            .args(["--seeds", "1", "--rounds", "1", "--jobs", "1"])
            .args(given)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        support::assert_ok(&run);
        let doc = support::results_json(&out);
        let command = doc["command"].as_str().unwrap();
        let words = format!(" {} --out {}", given.join(" "), out.display());
        assert!(
            command.ends_with(&format!("{}{named}", words.replace("  ", " "))),
            "{given:?}: {command}"
        );
        assert_eq!(doc["runs"][0]["net"], "tabular");
        let summary = std::fs::read_to_string(out.join("summary.md")).unwrap();
        assert_says(&summary, &format!("Command: `{command}`"));
    }
}
