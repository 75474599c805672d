//! The shard fuzzer: mutated shard files (random edits of their text, and edits of their
//! numbers and lists sealed again as a careful forger would) never panic, never take 10 s, and
//! never merge into runs that differ from the untouched shards' without an error.

use crate::support;
use hiirl::teach::driver::RunSummary;
use hiirl::teach::shard::{merge, parse_shard, ShardFile};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Two shard texts of one small grid12 experiment (absolute map path, so the merge finds the
/// map from any folder) and the runs their merge gives.
struct Fixture {
    _dir: tempfile::TempDir,
    texts: [String; 2],
    runs: Vec<(usize, RunSummary)>,
}

fn fixture() -> &'static Fixture {
    static FIXTURE: std::sync::OnceLock<Fixture> = std::sync::OnceLock::new();
    FIXTURE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let map = dir.path().join("grid12.ron");
        std::fs::copy(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron"),
            &map,
        )
        .unwrap();
        let out = dir.path().join("sh");
        for slice in ["0/2", "1/2"] {
            let run = std::process::Command::new(env!("CARGO_BIN_EXE_hiirl"))
                .args([
                    "experiment",
                    "--methods",
                    "hiirl,maxent",
                    "--net",
                    "tabular",
                ])
                .args([
                    "--seeds", "2", "--rounds", "1", "--iters", "1", "--jobs", "1",
                ])
                .arg("--maps")
                .arg(&map)
                .args(["--shard", slice, "--out"])
                .arg(&out)
                .output()
                .unwrap();
            support::assert_ok(&run);
        }
        let texts = [0, 1]
            .map(|k| std::fs::read_to_string(out.join(format!("shard-{k}-of-2.json"))).unwrap());
        let shards = texts
            .iter()
            .map(|t| (PathBuf::from("s"), parse_shard(t.as_bytes(), "s").unwrap()))
            .collect();
        let runs = merge(shards).unwrap().runs;
        Fixture {
            _dir: dir,
            texts,
            runs,
        }
    })
}

/// Random edits of the text: a character replaced, inserted or removed, or the text cut.
fn edit_text(text: &str, rng: &mut ChaCha8Rng) -> String {
    let mut chars: Vec<char> = text.chars().collect();
    const ODD: [char; 12] = [
        '0', '9', '-', '"', ',', '{', '}', '[', ']', 'e', '\u{0}', 'é',
    ];
    for _ in 0..rng.random_range(1..4) {
        if chars.is_empty() {
            break;
        }
        let i = rng.random_range(0..chars.len());
        let c = ODD[rng.random_range(0..ODD.len())];
        match rng.random_range(0..4) {
            0 => chars[i] = c,
            1 => chars.insert(i, c),
            2 => {
                chars.remove(i);
            }
            _ => chars.truncate(i),
        }
    }
    chars.into_iter().collect()
}

/// Numbers a careless or hostile edit puts in.
fn odd_number(rng: &mut ChaCha8Rng) -> Value {
    let pick: [Value; 10] = [
        0.into(),
        1.into(),
        2.into(),
        3.into(),
        7.into(),
        (-1).into(),
        1_000_000_000_000u64.into(),
        u64::MAX.into(),
        1e300.into(),
        100_000.into(),
    ];
    pick[rng.random_range(0..pick.len())].clone()
}

/// Edit one structural field (the slice, the identity's counts and lists, the indices, a run's
/// index, seed or method, the failures), never a run's results (which a careful forger could
/// change undetectably), then seal the file again if it still is a shard file.
fn edit_structure(text: &str, rng: &mut ChaCha8Rng) -> String {
    let mut v: Value = serde_json::from_str(text).unwrap();
    let n = odd_number(rng);
    match rng.random_range(0..12) {
        0 => v["shard"]["k"] = n,
        1 => v["shard"]["n"] = n,
        2 => v["identity"]["seeds"] = n,
        3 => v["identity"]["runs"] = n,
        4 => {
            let m = v["identity"]["methods"].as_array_mut().unwrap();
            if rng.random() {
                m.push("wos".into());
            } else {
                m.pop();
            }
        }
        5 => {
            let maps = v["identity"]["maps"].as_array_mut().unwrap();
            let first = maps[0].clone();
            maps.push(first);
        }
        6 => {
            let ix = v["indices"].as_array_mut().unwrap();
            match rng.random_range(0..3) {
                0 => ix.push(n),
                1 => {
                    ix.pop();
                }
                _ => {
                    if let Some(first) = ix.first_mut() {
                        *first = n;
                    }
                }
            }
        }
        7 => {
            if let Some(r) = v["runs"].as_array_mut().unwrap().first_mut() {
                r["index"] = n;
            }
        }
        8 => {
            if let Some(r) = v["runs"].as_array_mut().unwrap().first_mut() {
                r["run"]["seed"] = n;
            }
        }
        9 => {
            let runs = v["runs"].as_array_mut().unwrap();
            match rng.random_range(0..3) {
                0 => {
                    runs.pop();
                }
                1 => {
                    if let Some(first) = runs.first().cloned() {
                        runs.push(first);
                    }
                }
                _ => {
                    if let Some(r) = runs.first_mut() {
                        r["run"]["method"] = "wr".into();
                    }
                }
            }
        }
        10 => v["failed"]
            .as_array_mut()
            .unwrap()
            .push("grid12 hiirl seed 1: gone".into()),
        _ => v["identity"]["overrides"]["rounds"] = n,
    }
    match serde_json::from_value::<ShardFile>(v.clone()) {
        Ok(s) => serde_json::to_string_pretty(&s.seal()).unwrap(),
        Err(_) => v.to_string(),
    }
}

#[test]
fn mutated_shards_never_panic_hang_or_change_the_merged_runs() {
    let fx = fixture();
    let cases = support::fuzz_cases();
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let (mut panics, mut hangs, mut changed, mut merged, mut refused) = (0, 0, 0, 0, 0);
    let started = Instant::now();
    for case in 0..cases {
        let which = rng.random_range(0..2);
        let mut texts = fx.texts.clone();
        texts[which] = if rng.random() {
            edit_text(&texts[which], &mut rng)
        } else {
            edit_structure(&texts[which], &mut rng)
        };
        let t0 = Instant::now();
        let outcome = std::panic::catch_unwind(|| {
            let shards = texts
                .iter()
                .enumerate()
                .map(|(k, t)| {
                    let label = format!("shard-{k}-of-2.json");
                    parse_shard(t.as_bytes(), &label).map(|s| (PathBuf::from(label), s))
                })
                .collect::<Result<Vec<_>, _>>()?;
            merge(shards).map(|m| m.runs)
        });
        if t0.elapsed() > Duration::from_secs(10) {
            hangs += 1;
            eprintln!("case {case}: {:?}", t0.elapsed());
        }
        match outcome {
            Err(_) => {
                panics += 1;
                eprintln!("case {case} panicked on:\n{}", texts[which]);
            }
            Ok(Err(e)) => {
                refused += 1;
                assert!(!e.to_string().is_empty());
            }
            Ok(Ok(runs)) => {
                merged += 1;
                if runs != fx.runs {
                    changed += 1;
                    eprintln!("case {case} merged other runs from:\n{}", texts[which]);
                }
            }
        }
    }
    eprintln!(
        "shard fuzzer: {cases} cases in {:.1} s: {refused} refused, {merged} merged (the same runs), {panics} panics, {hangs} over 10 s, {changed} with other runs",
        started.elapsed().as_secs_f64()
    );
    assert_eq!((panics, hangs, changed), (0, 0, 0));
    assert!(
        refused > 0,
        "no mutation was refused: the fuzzer mutates nothing"
    );
}

/// Shard texts with `edit` made to shard 1's JSON and sealed again, merged.
fn merge_edited(edit: impl Fn(&mut Value)) -> Result<Vec<(usize, RunSummary)>, String> {
    let fx = fixture();
    let mut v: Value = serde_json::from_str(&fx.texts[1]).unwrap();
    edit(&mut v);
    let resealed = serde_json::from_value::<ShardFile>(v).map_err(|e| e.to_string())?;
    let shards = vec![
        (
            PathBuf::from("a.json"),
            parse_shard(fx.texts[0].as_bytes(), "a.json").unwrap(),
        ),
        (PathBuf::from("b.json"), resealed.seal()),
    ];
    merge(shards).map(|m| m.runs).map_err(|e| e.to_string())
}

/// Issue 28 LOW: a resealed shard whose run disagrees with the command (its protocol, subgoals,
/// rounds, or a figure the map and its curve decide) is refused, naming the run.
#[test]
fn resealed_runs_that_disagree_with_the_command_are_refused() {
    type Edit = (&'static str, fn(&mut Value));
    let edits: [Edit; 6] = [
        ("protocol", |v| {
            v["runs"][0]["run"]["protocol"] = "paper".into()
        }),
        ("subgoals", |v| {
            v["runs"][0]["run"]["subgoals"] = "every:3".into()
        }),
        ("rounds", |v| v["runs"][0]["run"]["rounds"] = 7.into()),
        ("oracle", |v| {
            v["runs"][0]["run"]["oracle_steps"] = 1.0.into()
        }),
        ("ratio", |v| {
            v["runs"][0]["run"]["final_cost_ratio"] = 1.0.into()
        }),
        ("stable", |v| {
            v["runs"][0]["run"]["demo_steps_to_stable_oracle"] = 3.into()
        }),
    ];
    for (what, edit) in edits {
        let err = merge_edited(edit).expect_err(what);
        assert!(
            err.contains("does not hold its slice's runs: its run"),
            "{what}: {err}"
        );
    }
}

/// Issue 28 LOW: shards of two builds of one version are refused, naming both builds; a map
/// named differently shows its names, not one hash twice; `--protocol robust` (the default)
/// and no flag are one command.
#[test]
fn shards_of_two_builds_are_refused_and_equal_settings_worded_apart_merge() {
    let err = merge_edited(|v| {
        v["made_on"]["hiirl"] = "0.1.0 (0000000)".into();
    })
    .unwrap_err();
    assert!(err.contains("build hiirl 0.1.0 (0000000)"), "{err}");
    let err = merge_edited(|v| v["identity"]["maps"][0]["name"] = "other".into()).unwrap_err();
    assert!(err.contains("names it `other`"), "{err}");
    let runs = merge_edited(|v| v["identity"]["overrides"]["protocol"] = "Robust".into())
        .expect("--protocol robust is the default");
    assert_eq!(runs, fixture().runs);
    let err =
        merge_edited(|v| v["identity"]["overrides"]["protocol"] = "Paper".into()).unwrap_err();
    assert!(err.contains("shards of different commands"), "{err}");
}
