//! Saved sessions: exact resume, byte-identical round trips, refusals that touch nothing,
//! survival of kill -9 mid-save, and fuzzed loading.

use crate::support;
use hiirl::irl::irlff::{TrainConfig, Trainer};
use hiirl::store::{self, StoreError};
use hiirl::teach::driver::Run;
use hiirl::teach::{AutoExpert, Method, ProtocolConfig};
use hiirl::world::map_file::load_world;
use proptest::prelude::*;
use std::path::{Path, PathBuf};

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A copy of grid12 in `dir` (so tests can change it without touching the bundled map).
fn map_copy(dir: &Path) -> PathBuf {
    let p = dir.join("grid12.ron");
    std::fs::copy(repo().join("maps/grid12.ron"), &p).unwrap();
    p
}

fn small() -> (ProtocolConfig, TrainConfig) {
    (
        ProtocolConfig {
            rounds: 3,
            ..ProtocolConfig::default()
        },
        TrainConfig {
            iters: 12,
            ..TrainConfig::default()
        },
    )
}

#[test]
fn resume_is_exact() {
    let dir = tempfile::tempdir().unwrap();
    let map = map_copy(dir.path());
    let world = load_world(&map).unwrap();
    let (pcfg, tcfg) = small();
    let mut straight = Run::new(&world, Method::HiIrl, pcfg, tcfg, 9).unwrap();
    straight
        .run(&world, &mut AutoExpert, Some(4), &mut |_| {})
        .unwrap();

    let mut first = Run::new(&world, Method::HiIrl, pcfg, tcfg, 9).unwrap();
    first
        .run(&world, &mut AutoExpert, Some(2), &mut |_| {})
        .unwrap();
    let path = dir.path().join("s.ron");
    store::save(&path, &map, &first).unwrap();
    drop(first);
    let mut loaded = store::load(&path).unwrap();
    loaded
        .run
        .run(&loaded.world, &mut AutoExpert, Some(2), &mut |_| {})
        .unwrap();

    assert_eq!(straight.protocol.curve().len(), 4);
    assert_eq!(straight.protocol.curve(), loaded.run.protocol.curve());
    assert_eq!(straight.protocol.demos(), loaded.run.protocol.demos());
    assert_eq!(
        straight.trainer.reward(),
        loaded.run.trainer.reward(),
        "rewards differ after resume"
    );
}

#[test]
fn save_load_save_gives_byte_identical_files() {
    let dir = tempfile::tempdir().unwrap();
    let map = map_copy(dir.path());
    let world = load_world(&map).unwrap();
    let (pcfg, tcfg) = small();
    let mut run = Run::new(&world, Method::Wr, pcfg, tcfg, 4).unwrap();
    run.run(&world, &mut AutoExpert, Some(2), &mut |_| {})
        .unwrap();
    let a = dir.path().join("a.ron");
    store::save(&a, &map, &run).unwrap();
    let loaded = store::load(&a).unwrap();
    let b = dir.path().join("b.ron");
    store::save(&b, &map, &loaded.run).unwrap();
    let (fa, fb) = (
        store::read_session_file(&a).unwrap(),
        store::read_session_file(&b).unwrap(),
    );
    let ta = std::fs::read_to_string(&a).unwrap();
    let tb = std::fs::read_to_string(&b).unwrap();
    // The files differ only in the weights' file name (named after the session), not in content.
    assert_eq!(
        ta.replace(&fa.weights.file, "W"),
        tb.replace(&fb.weights.file, "W")
    );
    assert_eq!(fa.weights.sha256, fb.weights.sha256);
    assert_eq!(
        std::fs::read(dir.path().join(&fa.weights.file)).unwrap(),
        std::fs::read(dir.path().join(&fb.weights.file)).unwrap()
    );
    // Saving the loaded session over itself leaves both files byte-identical.
    let before = std::fs::read(&a).unwrap();
    store::save(&a, &map, &loaded.run).unwrap();
    assert_eq!(before, std::fs::read(&a).unwrap());
}

fn saved(dir: &Path) -> (PathBuf, PathBuf) {
    let map = map_copy(dir);
    let world = load_world(&map).unwrap();
    let (pcfg, tcfg) = small();
    let mut run = Run::new(&world, Method::HiIrl, pcfg, tcfg, 2).unwrap();
    run.run(&world, &mut AutoExpert, Some(1), &mut |_| {})
        .unwrap();
    let path = dir.join("s.ron");
    store::save(&path, &map, &run).unwrap();
    (path, map)
}

/// Load must fail with a message containing `want`, leaving the file as it was.
fn refused(path: &Path, want: &str) -> StoreError {
    let before = std::fs::read(path).unwrap();
    let err = store::load(path).err().expect("the load was refused");
    assert!(err.to_string().contains(want), "{err}");
    assert_eq!(
        before,
        std::fs::read(path).unwrap(),
        "a refused load changed the file"
    );
    err
}

#[test]
fn a_changed_map_is_detected() {
    let dir = tempfile::tempdir().unwrap();
    let (path, map) = saved(dir.path());
    let text = std::fs::read_to_string(&map)
        .unwrap()
        .replace("grid world of the HI-IRL paper", "grid world, edited");
    std::fs::write(&map, text).unwrap();
    refused(&path, "has changed since the session was saved");
}

#[test]
fn unknown_versions_truncations_and_edits_are_refused_with_a_place() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = saved(dir.path());
    let good = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&path, good.replacen("version: 1,", "version: 7,", 1)).unwrap();
    refused(
        &path,
        "session format version 7 is not supported; this build reads version 1",
    );
    std::fs::write(&path, &good[..good.len() / 2]).unwrap();
    let err = refused(&path, "not a valid session");
    assert!(matches!(err, StoreError::At { .. }), "{err}");
    std::fs::write(&path, good.replacen("seed:", "sead:", 1)).unwrap();
    let err = refused(&path, "not a valid session");
    assert!(
        err.to_string().starts_with(&format!("{}:", path.display())),
        "{err}"
    );
    // A hand edit that breaks a path through the map.
    let edited = good.replacen("states: [", "states: [60000, ", 1);
    std::fs::write(&path, edited).unwrap();
    refused(&path, "does not fit the map");
    // Weights that do not match their hash.
    std::fs::write(&path, &good).unwrap();
    let wfile = store::read_session_file(&path).unwrap().weights.file;
    let wpath = dir.path().join(wfile);
    let mut w = std::fs::read(&wpath).unwrap();
    let last = w.len() - 1;
    w[last] ^= 1;
    std::fs::write(&wpath, w).unwrap();
    refused(&path, "does not match the hash");
}

#[test]
fn a_damaged_file_is_listed_with_its_reason() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = saved(dir.path());
    std::fs::write(dir.path().join("broken.ron"), "(version: 1, map:").unwrap();
    let list = store::list(dir.path()).unwrap();
    // The session, the broken file, and the map copy (a .ron that is no session).
    assert_eq!(list.len(), 3);
    let broken = list
        .iter()
        .find(|l| l.path.ends_with("broken.ron"))
        .unwrap();
    assert!(
        matches!(&broken.state, store::ListingState::Damaged(why) if why.contains("not a valid session"))
    );
    let good = list.iter().find(|l| Path::new(&l.path) == path).unwrap();
    assert!(
        matches!(
            &good.state,
            store::ListingState::Ok {
                round: 1,
                demo_steps: 24,
                ..
            }
        ),
        "{:?}",
        good.state
    );
}

#[test]
fn a_read_only_folder_is_a_clear_error_and_the_old_save_survives() {
    let dir = tempfile::tempdir().unwrap();
    let (path, map) = saved(dir.path());
    let before = std::fs::read(&path).unwrap();
    let loaded = store::load(&path).unwrap();
    // Saving to a path under a regular file cannot work anywhere, even as root.
    let blocker = dir.path().join("not-a-dir");
    std::fs::write(&blocker, "x").unwrap();
    let err = store::save(&blocker.join("s.ron"), &map, &loaded.run).unwrap_err();
    assert!(matches!(err, StoreError::Io { .. }), "{err}");
    assert_eq!(before, std::fs::read(&path).unwrap());
}

#[test]
fn kill_9_mid_save_leaves_a_loadable_session() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = saved(dir.path());
    let bin = env!("CARGO_BIN_EXE_hiirl");
    for i in 0..16u64 {
        let mut child = std::process::Command::new(bin)
            .current_dir(dir.path())
            .args(["replay", "--rounds", "0", "--load"])
            .arg(&path)
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(std::time::Duration::from_millis(20 + 23 * i));
        let _ = child.kill();
        let _ = child.wait();
        let loaded = store::load(&path);
        assert!(
            loaded.is_ok(),
            "after a kill at {} ms: {}",
            20 + 23 * i,
            loaded.err().unwrap()
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(support::fuzz_cases()))]

    /// Any edit of a real session text is loaded or refused, never a panic.
    #[test]
    fn mutated_sessions_never_panic(edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<char>(), 0u8..4), 1..6)) {
        let (text, world) = fixture();
        let mut chars: Vec<char> = text.chars().collect();
        for (at, c, kind) in edits {
            if chars.is_empty() { break; }
            let i = at.index(chars.len());
            match kind {
                0 => chars[i] = c,
                1 => chars.insert(i, c),
                2 => { chars.remove(i); }
                _ => chars.truncate(i),
            }
        }
        let text: String = chars.into_iter().collect();
        if let Ok(session) = store::parse_session(&text, "fuzz.ron") {
            if session.protocol.check(world).is_ok() {
                if let Ok(mut t) = Trainer::new(world, session.train, session.seed) {
                    let _ = t.restore_state(session.trainer.clone());
                }
                let _ = session.protocol.need();
            }
        }
    }
}

/// A saved session's text and its world, made once.
fn fixture() -> &'static (String, hiirl::world::World) {
    static FIXTURE: std::sync::OnceLock<(String, hiirl::world::World)> = std::sync::OnceLock::new();
    FIXTURE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let (path, map) = saved(dir.path());
        (
            std::fs::read_to_string(path).unwrap(),
            load_world(&map).unwrap(),
        )
    })
}

/// `edit` applied to a good save must be refused untouched with `want`, quickly, and nothing
/// else in the folder may appear or change.
fn edit_refused(path: &Path, good: &str, from: &str, to: &str, want: &str) {
    let edited = good.replacen(from, to, 1);
    assert_ne!(edited, good, "`{from}` is not in the save");
    std::fs::write(path, &edited).unwrap();
    let dir = path.parent().unwrap();
    let listing = || {
        let mut v: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| {
                let p = e.unwrap().path();
                let bytes = std::fs::read(&p).unwrap();
                (p, bytes)
            })
            .collect();
        v.sort();
        v
    };
    let before = listing();
    let started = std::time::Instant::now();
    let err = store::load(path).err().expect("the load was refused");
    assert!(
        started.elapsed() < std::time::Duration::from_secs(10),
        "{to}: took {:?}",
        started.elapsed()
    );
    assert!(err.to_string().contains(want), "{to}: {err}");
    assert_eq!(before, listing(), "a refused load changed the folder");
}

#[test]
fn out_of_range_settings_absurd_rounds_and_huge_nets_are_refused_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = saved(dir.path());
    let good = std::fs::read_to_string(&path).unwrap();
    let cases = [
        // A net this wide took 4.8 GB and a minute to build before its weights were checked.
        (
            "channels: 16,",
            "channels: 100000,",
            "net channels = 100000 is out of range: it must be from 1 to 256",
        ),
        ("fc1: 32,", "fc1: 0,", "net fc1 = 0 is out of range"),
        ("lr: 0.01,", "lr: inf,", "lr = inf is out of range"),
        ("lr: 0.01,", "lr: NaN,", "lr = NaN is out of range"),
        ("lr: 0.01,", "lr: -0.01,", "lr = -0.01 is out of range"),
        (
            "gamma: 0.98,",
            "gamma: 1.0,",
            "gamma = 1 is out of range: it must be greater than 0 and less than 1",
        ),
        ("gamma: 0.98,", "gamma: 2.0,", "gamma = 2 is out of range"),
        ("gamma: 0.98,", "gamma: NaN,", "gamma = NaN is out of range"),
        (
            "iters: 12,",
            "iters: 0,",
            "iters = 0 is out of range: it must be from 1 to 100000",
        ),
        (
            "iters: 12,",
            "iters: 18446744073709551615,",
            "iters = 18446744073709551615 is out of range",
        ),
        (
            "lambda: 1000.0,",
            "lambda: 0.0,",
            "lambda = 0 is out of range",
        ),
        (
            "lambda_min: 100.0,",
            "lambda_min: -1.0,",
            "lambda_min = -1 is out of range",
        ),
        (
            "alpha_lambda: 0.95,",
            "alpha_lambda: 1.5,",
            "alpha_lambda = 1.5 is out of range",
        ),
        (
            "max_sweeps: 20000,",
            "max_sweeps: 0,",
            "planner max_sweeps = 0 is out of range",
        ),
        (
            "step_thr: 4,",
            "step_thr: 4294967295,",
            "step_thr = 4294967295 is out of range: it must be from 0 to 10000",
        ),
        (
            "rounds: 3,",
            "rounds: 0,",
            "rounds = 0 is out of range: it must be from 1 to 1000",
        ),
        (
            "\n        round: 1,",
            "\n        round: 18446744073709551615,",
            "round 18446744073709551615 is past the session's 3 rounds",
        ),
    ];
    for (from, to, want) in cases {
        edit_refused(&path, &good, from, to, want);
    }
    // `hiirl sessions` marks such a save damaged with the same reason.
    std::fs::write(
        &path,
        good.replacen("channels: 16,", "channels: 100000,", 1),
    )
    .unwrap();
    let list = store::list(dir.path()).unwrap();
    let mine = list.iter().find(|l| Path::new(&l.path) == path).unwrap();
    assert!(
        matches!(&mine.state, store::ListingState::Damaged(why) if why.contains("net channels = 100000")),
        "{:?}",
        mine.state
    );
}

#[test]
fn invalid_utf8_and_a_byte_order_mark_are_refused_at_their_place() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = saved(dir.path());
    let good = std::fs::read_to_string(&path).unwrap();
    let label = path.display().to_string();

    std::fs::write(&path, format!("\u{feff}{good}")).unwrap();
    let err = refused(&path, &format!("{label}:1:1: "));
    assert!(err.to_string().contains("byte-order mark"), "{err}");

    // A 0xFF byte in place of the `s` of `    seed: ...`.
    let at = good.find("\n    seed:").unwrap() + 1 + 4;
    let line = good[..at].matches('\n').count() + 1;
    let mut bytes = good.clone().into_bytes();
    bytes[at] = 0xff;
    std::fs::write(&path, bytes).unwrap();
    let err = refused(&path, &format!("{label}:{line}:5: "));
    assert!(err.to_string().contains("not valid UTF-8"), "{err}");
}

/// An out-of-range value for one setting (in the save's RON syntax) with the field it replaces.
fn bad_setting() -> impl Strategy<Value = (&'static str, String)> {
    let non_finite = prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)];
    // Below or at 0, non-finite, or above `hi` where the setting has an upper bound.
    let float = move |field: &'static str, hi: Option<f64>| {
        let low = prop_oneof![non_finite.clone(), Just(0.0), -1e300..0.0f64];
        let any = match hi {
            Some(hi) => prop_oneof![low, (hi * 1.000_001)..1e300].boxed(),
            None => low.boxed(),
        };
        any.prop_map(move |v| (field, format!("{v:?}")))
    };
    let count = |field: &'static str, lo: u64, hi: u64| {
        let low = if lo > 0 {
            Just(0u64).boxed()
        } else {
            (hi + 1..=u64::MAX).boxed()
        };
        prop_oneof![low, hi + 1..=u64::MAX].prop_map(move |v| (field, v.to_string()))
    };
    prop_oneof![
        float("lr", None),
        float("lambda", None),
        // Above the fixture's lambda of 1000.
        float("lambda_min", Some(1000.0)),
        float("alpha_lambda", Some(1.0)),
        float("gamma", Some(1.0)),
        Just(("gamma", "1.0".to_string())),
        float("vi_tol", Some(1.0)),
        float("svf_tol", Some(1.0)),
        count("iters", 1, 100_000),
        count("channels", 1, 256),
        count("fc1", 1, 1024),
        count("max_sweeps", 1, 1_000_000),
        count("initial_demos", 1, 100),
        count("attempts", 1, 100),
        count("rounds", 1, 1000),
        (10_001..=u64::from(u32::MAX)).prop_map(|v| ("step_thr", v.to_string())),
        // The fixture has 3 rounds; any round past them is absurd.
        (4..=u64::MAX).prop_map(|v| ("round", v.to_string())),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(support::fuzz_cases()))]

    /// A save with any out-of-range, non-finite or huge setting or count is refused, quickly,
    /// touching nothing (never a panic, never a net built for it).
    #[test]
    fn out_of_range_settings_are_always_refused_untouched((field, value) in bad_setting()) {
        let (good, _) = fixture();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.ron");
        // Replace the field's first value at the protocol/train level (8 or more spaces deep).
        let key = format!("\n        {field}: ");
        let key = if good.contains(&key) { key } else { format!("\n            {field}: ") };
        let at = good.find(&key).unwrap() + key.len();
        let end = at + good[at..].find(',').unwrap();
        let edited = format!("{}{value}{}", &good[..at], &good[end..]);
        std::fs::write(&path, &edited).unwrap();
        let started = std::time::Instant::now();
        let err = store::load(&path).err();
        prop_assert!(started.elapsed() < std::time::Duration::from_secs(10));
        let err = err.expect("an out-of-range save was loaded");
        // The weights file is absent here, so only the settings check can give this message.
        prop_assert!(err.to_string().contains("out of range"), "{field}: {value}: {err}");
        prop_assert_eq!(std::fs::read_to_string(&path).unwrap(), edited);
        prop_assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
