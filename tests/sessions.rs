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
