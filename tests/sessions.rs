//! Saved sessions: exact resume, byte-identical round trips, refusals that touch nothing,
//! survival of kill -9 mid-save, and fuzzed loading.

use crate::support;
use hiirl::irl::irlff::{TrainConfig, Trainer};
use hiirl::irl::Solver;
use hiirl::store::{self, MapSource, SessionLock, StoreError};
use hiirl::teach::driver::Run;
use hiirl::teach::{AutoExpert, Method, ProtocolConfig, SubgoalSource};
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

/// The map at `path`, read and hashed now (as a session does when it opens its map).
fn src(path: &Path) -> MapSource {
    MapSource::read(path).unwrap()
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
    store::save(&path, &src(&map), &first, &mut None).unwrap();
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

/// A state-cnn session loads with its weights unchanged and the reward it was saved with
/// (the loaded trainer recomputes it from the net).
#[test]
fn a_state_cnn_session_loads_with_the_same_weights_and_reward() {
    use hiirl::irl::net::{sorted_vars, NetKind};
    let dir = tempfile::tempdir().unwrap();
    let map = map_copy(dir.path());
    let world = load_world(&map).unwrap();
    let (pcfg, _) = small();
    let tcfg = TrainConfig {
        iters: 4,
        ..TrainConfig::for_world_net(&world, NetKind::StateCnn)
    };
    let mut first = Run::new(&world, Method::HiIrl, pcfg, tcfg, 5).unwrap();
    first
        .run(&world, &mut AutoExpert, Some(1), &mut |_| {})
        .unwrap();
    let path = dir.path().join("cnn.ron");
    store::save(&path, &src(&map), &first, &mut None).unwrap();
    let loaded = store::load(&path).unwrap();
    assert_eq!(loaded.run.trainer.net().kind(), Some(NetKind::StateCnn));
    let values = |t: &Trainer| -> Vec<(String, Vec<f32>)> {
        sorted_vars(t.net().varmap())
            .into_iter()
            .map(|(name, v)| {
                let x = v.as_tensor().flatten_all().unwrap().to_vec1().unwrap();
                (name, x)
            })
            .collect()
    };
    assert_eq!(values(&first.trainer), values(&loaded.run.trainer));
    assert_eq!(first.trainer.reward(), loaded.run.trainer.reward());
    assert!(first.trainer.reward().iter().any(|r| *r != 0.0));
}

#[test]
fn a_noisy_teachers_run_resumes_with_its_own_stream() {
    use hiirl::irl::net::NetKind;
    use hiirl::teach::imperfect::TeacherKind;
    let dir = tempfile::tempdir().unwrap();
    let map = map_copy(dir.path());
    let world = load_world(&map).unwrap();
    // The paper's protocol, under which seed 1 struggles in round 1 (see below).
    let pcfg = ProtocolConfig {
        protocol: hiirl::teach::ProtocolVariant::Paper,
        ..small().0
    };
    let tcfg = TrainConfig {
        iters: 12,
        ..TrainConfig::for_world_net(&world, NetKind::Tabular)
    };
    let noisy = TeacherKind::Noisy { eps: 0.3 };
    let fresh = || {
        Run::new(&world, Method::HiIrl, pcfg, tcfg, 1)
            .unwrap()
            .with_teacher(noisy)
    };
    let mut straight = fresh();
    straight.run_own(&world, Some(3), &mut |_| {}).unwrap();

    let mut first = fresh();
    first.run_own(&world, Some(1), &mut |_| {}).unwrap();
    let path = dir.path().join("noisy.ron");
    store::save(&path, &src(&map), &first, &mut None).unwrap();
    drop(first);
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("teacher: \"noisy:0.3\""), "{text}");
    assert!(text.contains("teacher_rng:"), "{text}");
    let mut loaded = store::load(&path).unwrap();
    assert_eq!(loaded.run.teacher().kind(), noisy);
    loaded
        .run
        .run_own(&loaded.world, Some(2), &mut |_| {})
        .unwrap();

    assert_eq!(straight.protocol.curve().len(), 3);
    assert_eq!(straight.protocol.curve(), loaded.run.protocol.curve());
    assert_eq!(straight.protocol.demos(), loaded.run.protocol.demos());
    // The teacher was noisy (some demonstration is longer than the shortest path) and was
    // asked again after the resume (seed 1 struggles in round 1), so the equality above needed
    // its restored stream.
    assert!(
        loaded
            .run
            .protocol
            .demos()
            .iter()
            .any(|d| d.request.is_some()),
        "no request after the resume"
    );
    let shortest =
        hiirl::world::paths::shortest_path(&world.mdp, world.mdp.start, &world.mdp.goals)
            .unwrap()
            .len();
    assert!(
        straight.protocol.demos()[0].traj.len() > shortest,
        "the first noisy demonstration took the shortest path"
    );
    assert_eq!(loaded.run.summary(&loaded.world).teacher, noisy);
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
    store::save(&a, &src(&map), &run, &mut None).unwrap();
    let mut loaded = store::load(&a).unwrap();
    let b = dir.path().join("b.ron");
    store::save(&b, &loaded.map, &loaded.run, &mut None).unwrap();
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
    store::save(&a, &loaded.map, &loaded.run, &mut loaded.lock).unwrap();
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
    store::save(&path, &src(&map), &run, &mut None).unwrap();
    (path, map)
}

/// `text` with the bracketed list that starts at `opening` (e.g. `demos: [`) emptied.
fn without_list(text: &str, opening: &str) -> String {
    let start = text.find(opening).expect("the list") + opening.len();
    let mut depth = 1;
    let end = start
        + text[start..]
            .char_indices()
            .find(|&(_, c)| {
                depth += match c {
                    '[' => 1,
                    ']' => -1,
                    _ => 0,
                };
                depth == 0
            })
            .expect("the list ends")
            .0;
    format!("{}{}", &text[..start], &text[end..])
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

/// A save made before sessions kept their map's text (no `taught`) still needs its map file
/// unchanged, as it always did.
#[test]
fn a_changed_map_is_detected() {
    let dir = tempfile::tempdir().unwrap();
    let (path, map) = saved(dir.path());
    std::fs::write(
        &path,
        without_taught(&std::fs::read_to_string(&path).unwrap()),
    )
    .unwrap();
    assert!(store::load(&path).is_ok(), "an old save loads as before");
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
    let err = store::save(&blocker.join("s.ron"), &src(&map), &loaded.run, &mut None).unwrap_err();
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

/// The `hiirl` binary in `dir`.
fn hiirl_in(dir: &Path, args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .current_dir(dir)
        .args(args)
        .output()
        .unwrap()
}

/// A one-round session of `map` and the world it runs on.
fn one_round(map: &MapSource) -> Run {
    let world = map.world().unwrap();
    let (pcfg, tcfg) = small();
    let mut run = Run::new(&world, Method::HiIrl, pcfg, tcfg, 2).unwrap();
    run.run(&world, &mut AutoExpert, Some(1), &mut |_| {})
        .unwrap();
    run
}

/// Saving uses the map text read at the start: it works after the map is deleted, and a map
/// edited during the run is not recorded as the map the run used (the save keeps the text it
/// was taught on; an old save without it is refused).
#[test]
fn saving_never_rereads_the_map() {
    let dir = tempfile::tempdir().unwrap();
    let map = map_copy(dir.path());
    let source = src(&map);
    let run = one_round(&source);
    let original = std::fs::read_to_string(&map).unwrap();
    std::fs::write(
        &map,
        original.replace("grid world of the HI-IRL paper", "edited"),
    )
    .unwrap();
    let path = dir.path().join("s.ron");
    store::save(&path, &source, &run, &mut None).unwrap();
    let file = store::read_session_file(&path).unwrap();
    assert_eq!(file.map.taught.as_deref(), Some(original.as_str()));
    assert_eq!(file.map.sha256, source.sha256);
    let old = dir.path().join("old.ron");
    let text = std::fs::read_to_string(&path).unwrap();
    std::fs::write(&old, without_taught(&text)).unwrap();
    refused(&old, "has changed since the session was saved");
    std::fs::write(&map, &original).unwrap();
    assert!(store::load(&path).is_ok());
    assert!(store::load(&old).is_ok());
    std::fs::remove_file(&map).unwrap();
    let gone = dir.path().join("gone.ron");
    store::save(&gone, &source, &run, &mut None).unwrap();
    let loaded = store::load(&gone).expect("its map is gone, its text is kept");
    assert_eq!(loaded.map.text, original);
    drop(loaded);
    std::fs::write(
        &old,
        without_taught(&std::fs::read_to_string(&gone).unwrap()),
    )
    .unwrap();
    let err = store::load(&old).err().expect("its map is gone");
    assert!(err.to_string().contains("cannot read its map"), "{err}");
}

/// A session of the built-in grid12 says so and loads without any map file.
#[test]
fn a_builtin_map_session_loads_without_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let label = dir.path().join("no-such-folder/grid12.ron");
    let source = MapSource::builtin(&label, hiirl::world::map_file::BUNDLED_GRID12);
    let run = one_round(&source);
    let path = dir.path().join("b.ron");
    store::save(&path, &source, &run, &mut None).unwrap();
    let file = store::read_session_file(&path).unwrap();
    assert!(
        file.map.builtin && file.map.text.is_none(),
        "{:?}",
        file.map
    );
    let loaded = store::load(&path).unwrap();
    assert_eq!(loaded.run.protocol.curve(), run.protocol.curve());
    assert!(loaded.map.builtin);
    drop(loaded);
    // A built-in map that differs from the recorded one is refused, untouched.
    let text = std::fs::read_to_string(&path).unwrap();
    let edited = text.replacen(&file.map.sha256, &"0".repeat(64), 1);
    std::fs::write(&path, edited).unwrap();
    refused(&path, "built-in map");
}

/// `--map <(cat map)` (a pipe): the session keeps the map text and loads later without it.
#[test]
fn a_piped_map_is_kept_inside_the_session() {
    let dir = tempfile::tempdir().unwrap();
    let map = repo().join("maps/grid12.ron");
    let script = format!(
        "{} replay --map <(cat {}) --rounds 1 --iters 5 --save p.ron",
        env!("CARGO_BIN_EXE_hiirl"),
        map.display()
    );
    let out = std::process::Command::new("bash")
        .current_dir(dir.path())
        .args(["-c", &script])
        .output()
        .unwrap();
    support::assert_ok(&out);
    let file = store::read_session_file(&dir.path().join("p.ron")).unwrap();
    let kept = file.map.text.as_deref().expect("the map text is kept");
    assert_eq!(kept, std::fs::read_to_string(&map).unwrap());
    assert_eq!(file.map.sha256, store::sha256_hex(kept.as_bytes()));
    let out = hiirl_in(dir.path(), &["replay", "--load", "p.ron", "--rounds", "1"]);
    support::assert_ok(&out);
}

/// `replay --save` prints the curve it computed even when the save fails, then exits non-zero.
#[test]
fn replay_prints_its_curve_when_the_save_fails() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("blocker"), "x").unwrap();
    let map = repo().join("maps/grid12.ron");
    let out = hiirl_in(
        dir.path(),
        &[
            "replay",
            "--map",
            map.to_str().unwrap(),
            "--rounds",
            "1",
            "--iters",
            "5",
            "--save",
            "blocker/s.ron",
        ],
    );
    assert!(!out.status.success());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("demo steps") && stdout.contains("oracle"),
        "{stdout}"
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("blocker"), "{stderr}");
}

/// `hiirl sessions` runs loading's checks: missing or mismatched weights, a changed map and a
/// protocol that does not fit the map are DAMAGED with the reason; the good save stays listed.
#[test]
fn sessions_marks_saves_that_would_not_load_damaged() {
    let dir = tempfile::tempdir().unwrap();
    let (path, map) = saved(dir.path());
    let good = std::fs::read_to_string(&path).unwrap();
    let file = store::read_session_file(&path).unwrap();
    let map_hash = file.map.sha256.clone();
    let cases = [
        (
            "noweights",
            good.replace(&file.weights.file, "gone.0123456789abcdef.safetensors"),
            "cannot read its weights",
        ),
        (
            "badhash",
            good.replace(&file.weights.sha256, &"1".repeat(64)),
            "does not match the hash",
        ),
        (
            "badmap",
            good.replace(&map_hash, &"2".repeat(64)),
            "does not match its recorded hash",
        ),
        (
            "badstates",
            good.replacen("states: [", "states: [60000, ", 1),
            "does not fit the map",
        ),
        // M10: what loading refuses, listing refuses too, with loading's words.
        (
            "nantheta",
            good.replacen("theta_f: [", "theta_f: [NaN, ", 1),
            "the saved theta_f's value 0 is NaN",
        ),
        (
            "nodemos",
            without_list(&good, "demos: ["),
            "trained rounds but no demonstrations",
        ),
    ];
    for (name, text, _) in &cases {
        std::fs::write(dir.path().join(format!("{name}.ron")), text).unwrap();
    }
    let list = store::list(dir.path()).unwrap();
    for (name, _, why) in &cases {
        let l = list
            .iter()
            .find(|l| l.path.ends_with(&format!("{name}.ron")))
            .unwrap();
        assert!(
            matches!(&l.state, store::ListingState::Damaged(w) if w.contains(why)),
            "{name}: {:?}",
            l.state
        );
    }
    let ok = list.iter().find(|l| Path::new(&l.path) == path).unwrap();
    assert!(
        matches!(ok.state, store::ListingState::Ok { .. }),
        "{:?}",
        ok.state
    );
    // A map edited after the save: the good session goes on with the file (only its
    // description changed), and says so.
    let text = std::fs::read_to_string(&map)
        .unwrap()
        .replace("grid world", "grid, edited");
    std::fs::write(&map, text).unwrap();
    let list = store::list(dir.path()).unwrap();
    let ok = list.iter().find(|l| Path::new(&l.path) == path).unwrap();
    assert!(
        matches!(
            &ok.state,
            store::ListingState::Ok {
                map_use: store::MapUse::Edited,
                ..
            }
        ),
        "{:?}",
        ok.state
    );
}

/// The names in `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

/// A save sweeps what a killed save of the same session left (temporary files of any PID, an
/// unnamed weights file) and leaves other sessions' files alone.
#[test]
fn stale_temporary_files_of_the_session_are_swept() {
    let dir = tempfile::tempdir().unwrap();
    let map = map_copy(dir.path());
    let source = src(&map);
    let run = one_round(&source);
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let stale = [
        format!(".s.weights-{dead}.tmp"),
        format!(".s.ron.tmp-{dead}"),
        format!(".s.0123456789abcdef.safetensors.tmp-{}", std::process::id()),
        "s.0123456789abcdef.safetensors".to_string(),
    ];
    let others = [
        format!(".other.ron.tmp-{dead}"),
        "other.0123456789abcdef.safetensors".into(),
    ];
    for n in stale.iter().chain(&others) {
        std::fs::write(dir.path().join(n), "left over").unwrap();
    }
    let path = dir.path().join("s.ron");
    store::save(&path, &source, &run, &mut None).unwrap();
    let weights = store::read_session_file(&path).unwrap().weights.file;
    let mut want = vec![
        "grid12.ron".to_string(),
        "s.ron".into(),
        "s.ron.lock".into(),
        weights,
    ];
    want.extend(others.iter().cloned());
    want.sort();
    assert_eq!(names(dir.path()), want);
    assert!(store::load(&path).is_ok());
}

/// A save whose session file cannot be written (a folder in the way) leaves no new weights and
/// no temporary file behind, and the next save works.
#[test]
fn a_failed_save_leaves_no_orphan_files() {
    let dir = tempfile::tempdir().unwrap();
    let map = map_copy(dir.path());
    let source = src(&map);
    let run = one_round(&source);
    let path = dir.path().join("s.ron");
    std::fs::create_dir(&path).unwrap();
    let err = store::save(&path, &source, &run, &mut None).unwrap_err();
    assert!(matches!(err, StoreError::Io { .. }), "{err}");
    assert_eq!(names(dir.path()), ["grid12.ron", "s.ron", "s.ron.lock"]);
    std::fs::remove_dir(&path).unwrap();
    store::save(&path, &source, &run, &mut None).unwrap();
    assert_eq!(names(dir.path()).len(), 4, "{:?}", names(dir.path()));
    assert!(store::load(&path).is_ok());
}

/// One holder per session: a second lock (another open file) is refused naming the file, so is
/// a load; once the first is dropped both work. The refused load touched nothing.
#[test]
fn a_session_has_one_holder_at_a_time() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = saved(dir.path());
    let first = SessionLock::acquire(&path)
        .unwrap()
        .expect("a lock file can be made");
    let err = SessionLock::acquire(&path).unwrap_err();
    assert!(matches!(err, StoreError::Busy { .. }), "{err}");
    assert!(
        err.to_string().contains(&path.display().to_string()),
        "{err}"
    );
    let err = refused(&path, "in use by another hiirl process");
    assert!(matches!(err, StoreError::Busy { .. }), "{err}");
    drop(first);
    let loaded = store::load(&path).unwrap();
    assert!(matches!(store::load(&path), Err(StoreError::Busy { .. })));
    drop(loaded);
    assert!(SessionLock::acquire(&path).unwrap().is_some());
}

/// A second process on a session that one has loaded is refused with a message naming the
/// file, and neither the session nor its weights change.
#[test]
fn replay_load_of_a_session_in_use_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = saved(dir.path());
    let before: Vec<(String, Vec<u8>)> = names(dir.path())
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(dir.path().join(&n)).unwrap()))
        .collect();
    let held = store::load(&path).unwrap();
    let out = hiirl_in(dir.path(), &["replay", "--load", "s.ron", "--rounds", "1"]);
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("s.ron is in use by another hiirl process"),
        "{stderr}"
    );
    let after: Vec<(String, Vec<u8>)> = names(dir.path())
        .into_iter()
        .map(|n| (n.clone(), std::fs::read(dir.path().join(&n)).unwrap()))
        .collect();
    assert_eq!(before, after);
    drop(held);
    let out = hiirl_in(dir.path(), &["replay", "--load", "s.ron", "--rounds", "0"]);
    support::assert_ok(&out);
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

/// A session path that is a named pipe, or a file over the size cap, is refused at once (no
/// waiting for a writer, no reading gigabytes), by `load` and by the listing alike.
#[test]
fn a_pipe_or_an_oversized_file_is_refused_at_once() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe.ron");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let big = dir.path().join("big.ron");
    let f = std::fs::File::create(&big).unwrap();
    f.set_len(hiirl::world::limits::MAX_SESSION_BYTES + 1)
        .unwrap();
    drop(f);
    let t = Instant::now();
    let err = store::load(&fifo).err().expect("a pipe is no session");
    assert!(err.to_string().contains("not a regular file"), "{err}");
    let err = store::load(&big).err().expect("too big");
    assert!(err.to_string().contains("larger than the limit"), "{err}");
    let listed = store::list(dir.path()).unwrap();
    assert_eq!(listed.len(), 2);
    assert!(listed
        .iter()
        .all(|l| matches!(l.state, store::ListingState::Damaged(_))));
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
    // Nothing was made beside them (no lock file for a refused load).
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

/// The map read that `teach` and `replay` save from is the loader's: a named pipe with no
/// writer is refused at once (not waited on), and a file over the map cap is refused unread.
#[test]
fn the_session_map_read_is_capped_and_pipe_safe() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("map.ron");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let big = dir.path().join("big.ron");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(hiirl::world::limits::MAX_MAP_BYTES + 1)
        .unwrap();
    let t = Instant::now();
    let err = store::MapSource::read(&fifo).expect_err("a pipe nothing writes to");
    assert!(err.to_string().contains("pipe"), "{err}");
    let err = store::MapSource::read(&big).expect_err("too big");
    assert!(err.to_string().contains("larger than the limit"), "{err}");
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
}

/// A session of HI-IRL with suggested stars saves its source and resumes with it; one with the
/// map's stars writes no source at all (the files of older versions had none).
#[test]
fn the_subgoal_source_is_saved_only_when_not_the_maps() {
    let dir = tempfile::tempdir().unwrap();
    let map = map_copy(dir.path());
    let world = load_world(&map).unwrap();
    let (pcfg, tcfg) = small();
    let mut texts = Vec::new();
    for source in [SubgoalSource::Map, SubgoalSource::Suggested] {
        let cfg = ProtocolConfig {
            subgoals: source,
            ..pcfg
        };
        let mut run = Run::new(&world, Method::HiIrl, cfg, tcfg, 2).unwrap();
        run.run(&world, &mut AutoExpert, Some(1), &mut |_| {})
            .unwrap();
        let path = dir.path().join(format!("{}.ron", source.name()));
        store::save(&path, &src(&map), &run, &mut None).unwrap();
        let loaded = store::load(&path).unwrap();
        assert_eq!(loaded.run.protocol.config().subgoals, source);
        assert_eq!(loaded.run.protocol.subgoals(), run.protocol.subgoals());
        assert_eq!(loaded.run.summary(&world).subgoals, source);
        texts.push(std::fs::read_to_string(&path).unwrap());
    }
    assert!(!texts[0].contains("subgoals: Map"), "{}", texts[0]);
    assert!(texts[1].contains("subgoals: Suggested"), "{}", texts[1]);
}

#[test]
fn a_save_that_names_no_solver_resumes_with_the_reference_solver() {
    // Sessions saved before the fast solver became the default name no solver: they must go
    // on with the reference's arithmetic, as they were made; new sessions name theirs.
    let dir = tempfile::tempdir().unwrap();
    let map = map_copy(dir.path());
    let world = load_world(&map).unwrap();
    let (pcfg, tcfg) = small();
    assert_eq!(
        tcfg.planner.solver,
        Solver::Fast,
        "the default for new runs"
    );
    for solver in [Solver::Reference, Solver::Fast] {
        let mut cfg = tcfg;
        cfg.planner.solver = solver;
        let mut run = Run::new(&world, Method::HiIrl, pcfg, cfg, 4).unwrap();
        run.run(&world, &mut AutoExpert, Some(1), &mut |_| {})
            .unwrap();
        let path = dir.path().join(format!("{solver:?}.ron"));
        store::save(&path, &src(&map), &run, &mut None).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text.contains("solver:"), solver == Solver::Fast, "{text}");
        let mut loaded = store::load(&path).unwrap();
        assert_eq!(loaded.run.trainer.config().planner.solver, solver);
        // And it goes on as the uninterrupted run does.
        run.run(&world, &mut AutoExpert, Some(1), &mut |_| {})
            .unwrap();
        loaded
            .run
            .run(&loaded.world, &mut AutoExpert, Some(1), &mut |_| {})
            .unwrap();
        assert_eq!(
            run.trainer.reward(),
            loaded.run.trainer.reward(),
            "{solver:?}"
        );
    }
}

/// M4: a session made on a map whose path is not UTF-8 keeps the map's text inside it, so it
/// loads again.
#[test]
fn a_session_on_a_map_path_that_is_not_utf8_loads_again() {
    use std::os::unix::ffi::OsStrExt;
    let dir = tempfile::tempdir().unwrap();
    let map = dir.path().join(std::ffi::OsStr::from_bytes(b"g\xff.ron"));
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron"),
        &map,
    )
    .unwrap();
    let hiirl = || {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_hiirl"));
        c.current_dir(dir.path());
        c
    };
    let made = hiirl()
        .args([
            "replay", "--net", "tabular", "--rounds", "1", "--iters", "2", "--save", "s", "--map",
        ])
        .arg(&map)
        .output()
        .unwrap();
    crate::support::assert_ok(&made);
    let again = hiirl()
        .args(["replay", "--load", "saves/s.ron", "--rounds", "1"])
        .output()
        .unwrap();
    crate::support::assert_ok(&again);
}

/// H2: resuming a session keeps the weights that a copy of its RON (`a-backup.ron`, `a.bak`)
/// names, so the backup still loads; weights nothing names are still removed.
#[test]
fn resuming_keeps_the_weights_a_copy_of_the_session_names() {
    let dir = tempfile::tempdir().unwrap();
    let map = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron");
    let run = |args: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_hiirl"))
            .current_dir(dir.path())
            .args(args)
            .output()
            .unwrap();
        crate::support::assert_ok(&out);
    };
    let map = map.to_str().unwrap();
    run(&[
        "replay",
        "--map",
        map,
        "--net",
        "tabular",
        "--rounds",
        "1",
        "--iters",
        "2",
        "--save",
        "a",
        // Every round retrains (`robust` keeps the weights of a round that adds nothing).
        "--protocol",
        "paper",
    ]);
    let saves = dir.path().join("saves");
    std::fs::copy(saves.join("a.ron"), saves.join("a-backup.ron")).unwrap();
    std::fs::copy(saves.join("a.ron"), saves.join("a.bak")).unwrap();
    let first = store::read_session_file(&saves.join("a.ron"))
        .unwrap()
        .weights
        .file;
    run(&["replay", "--load", "saves/a.ron", "--rounds", "1"]);
    let second = store::read_session_file(&saves.join("a.ron"))
        .unwrap()
        .weights
        .file;
    assert_ne!(first, second, "the resumed run has new weights");
    assert!(
        saves.join(&first).exists(),
        "the backup's weights were removed"
    );
    for backup in ["a-backup.ron", "a.bak"] {
        assert!(
            store::load(&saves.join(backup)).is_ok(),
            "{backup} no longer loads"
        );
    }
    // With the copies gone, the next save removes the weights nothing names.
    std::fs::remove_file(saves.join("a-backup.ron")).unwrap();
    std::fs::remove_file(saves.join("a.bak")).unwrap();
    run(&["replay", "--load", "saves/a.ron", "--rounds", "1"]);
    assert!(!saves.join(&second).exists(), "unnamed weights stay");
}

/// H4: a map's name becomes a slug in the default save name, so `../../x` or `a/b` cannot put
/// a save, its lock or its weights outside `saves/`.
#[test]
fn default_save_names_of_hostile_map_names_stay_in_saves() {
    let mut world = load_world(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/maps/grid12.ron"
    )))
    .unwrap();
    for name in ["../../x/escaped", "a/b", "..", "/etc/passwd", "c:\\d", ""] {
        world.name = name.to_string();
        let stem = store::default_name(&world, Method::HiIrl);
        let path = store::save_path(&stem);
        assert_eq!(path.parent(), Some(Path::new("saves")), "{name}: {path:?}");
        assert_eq!(
            path.extension().and_then(|e| e.to_str()),
            Some("ron"),
            "{name}"
        );
        assert!(
            !stem.contains('/') && !stem.contains("..") && !stem.contains('\\'),
            "{stem}"
        );
    }
}

/// L12: a save name too long for its weights' and temporary files' names is refused before
/// the run, naming the limit.
#[test]
fn a_save_name_too_long_for_its_files_is_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let name = "n".repeat(250);
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .current_dir(dir.path())
        .args([
            "replay",
            "--map",
            concat!(env!("CARGO_MANIFEST_DIR"), "/maps/grid12.ron"),
        ])
        .args([
            "--net", "tabular", "--rounds", "1", "--iters", "2", "--save", &name,
        ])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("the session name is 250 bytes long; at most 200"),
        "{err}"
    );
    assert!(out.stdout.is_empty(), "the run went ahead");
}

/// M9, L5: a save whose learning curve holds NaN, a huge number, no test steps or more reached
/// than tested, or whose protocol settings hold an unknown field, is refused by name.
#[test]
fn a_save_with_nan_or_absurd_curve_numbers_or_an_unknown_setting_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = saved(dir.path());
    let text = std::fs::read_to_string(&path).unwrap();
    let first_mean = |with: &str| {
        let i = text.find("mean_steps: ").unwrap() + "mean_steps: ".len();
        let end = i + text[i..].find(',').unwrap();
        format!("{}{with}{}", &text[..i], &text[end..])
    };
    let reached = {
        let i = text.find("reached: ").unwrap() + "reached: ".len();
        let end = i + text[i..].find(',').unwrap();
        format!("{}99999{}", &text[..i], &text[end..])
    };
    let cases = [
        (first_mean("NaN"), "learning-curve point 0: mean_steps NaN"),
        (first_mean("inf"), "learning-curve point 0: mean_steps inf"),
        (
            first_mean("-1e308"),
            "learning-curve point 0: mean_steps -1e308",
        ),
        (
            reached,
            "learning-curve point 0: 5 steps, 5 costs and 99999 reached",
        ),
        (
            text.replacen("cfg: (", "cfg: (\n            subgoal: Random,", 1),
            "subgoal",
        ),
    ];
    for (bad, want) in cases {
        std::fs::write(&path, &bad).unwrap();
        let err = store::read_session_file(&path).expect_err("refused");
        assert!(err.to_string().contains(want), "{want}: {err}");
    }
}

/// M3: a lock file that is there but cannot be opened refuses the load instead of going on
/// unlocked (two processes could then share the session).
#[test]
fn a_lock_file_that_cannot_be_opened_refuses_the_session() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = saved(dir.path());
    let lock = dir.path().join("s.ron.lock");
    let _ = std::fs::remove_file(&lock);
    std::os::unix::fs::symlink("no-such-folder/x.lock", &lock).unwrap();
    let err = store::load(&path).err().map(|e| e.to_string());
    let err = err.expect("the load went on unlocked");
    assert!(err.contains("s.ron.lock cannot be opened"), "{err}");
    // A folder where no lock file can be made at all still loads (read-only saves).
    std::fs::remove_file(&lock).unwrap();
    assert!(store::load(&path).is_ok());
}

/// M10: a theta_f of the wrong length and one holding NaN are told apart (the message was
/// "32 finite values, but the net's FC1 has 32").
#[test]
fn theta_f_errors_say_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = saved(dir.path());
    let text = std::fs::read_to_string(&path).unwrap();
    let at = text.find("theta_f: [").unwrap() + "theta_f: [".len();
    let added = format!("{} 0.5,{}", &text[..at], &text[at..]);
    std::fs::write(&path, &added).unwrap();
    let err = store::load(&path)
        .err()
        .map(|e| e.to_string())
        .expect("refused");
    assert!(
        err.contains("values, but the net's FC1 has") && !err.contains("finite values"),
        "{err}"
    );
    let end = at + text[at..].find(',').unwrap();
    let replaced = format!("{} NaN{}", &text[..at], &text[end..]);
    std::fs::write(&path, &replaced).unwrap();
    let err = store::load(&path)
        .err()
        .map(|e| e.to_string())
        .expect("refused");
    assert!(err.contains("the saved theta_f's value 0 is NaN"), "{err}");
}

/// Stars marked but not confirmed when a session is saved (SIGTERM while marking) are kept in
/// the save and marked again on `--load`; a save without them writes no such field (older
/// saves read as before), and a kept star that is no state of the map is refused.
#[test]
fn unconfirmed_stars_are_saved_and_shown_again_on_load() {
    use hiirl::teach::{Need, Teacher};
    use hiirl::tui::app::{App, Screen};
    use std::sync::Arc;
    let dir = tempfile::tempdir().unwrap();
    let map = map_copy(dir.path());
    let world = load_world(&map).unwrap();
    let (pcfg, tcfg) = small();
    let mut run = Run::new(&world, Method::HiIrl, pcfg, tcfg, 2).unwrap();
    let need = run.protocol.need();
    let demo = AutoExpert.answer(&world, &need).expect("a demonstration");
    run.protocol.answer(&world, demo).unwrap();
    assert_eq!(run.protocol.need(), Need::Subgoals);
    // The person marks two stars on the marking screen, not yet confirmed.
    let mut app = App::resume(Arc::new(world.clone()), run.protocol.clone(), false);
    assert_eq!(app.screen(), Screen::Marking);
    let marks = vec![world.task.subgoals[0], world.mdp.start + 1];
    app.restore_stars(&marks);
    assert_eq!(app.unconfirmed_stars(), marks.as_slice());
    let path = dir.path().join("m.ron");
    store::save_parts(
        &path,
        &src(&map),
        &run.protocol,
        &run.trainer,
        run.seed(),
        run.teacher(),
        store::Aside {
            marks: app.unconfirmed_stars(),
            effort: None,
        },
        &mut None,
    )
    .unwrap();
    let loaded = store::load(&path).unwrap();
    assert_eq!(loaded.unconfirmed_stars, marks);
    let mut back = App::resume(Arc::new(loaded.world), loaded.run.protocol, false);
    assert!(back.marking().marks.is_empty());
    back.restore_stars(&loaded.unconfirmed_stars);
    assert_eq!(back.marking().marks, marks);
    assert!(
        back.status()
            .message
            .contains("2 stars marked before the save"),
        "{}",
        back.status().message
    );
    drop(loaded.lock);
    // Without stars the field is not written, and the save loads with none.
    let plain = dir.path().join("p.ron");
    store::save(&plain, &src(&map), &run, &mut None).unwrap();
    assert!(!std::fs::read_to_string(&plain)
        .unwrap()
        .contains("unconfirmed_stars"));
    assert!(store::load(&plain).unwrap().unconfirmed_stars.is_empty());
    // A kept star that is no state of the map is refused, the file untouched.
    let text = std::fs::read_to_string(&path).unwrap();
    let bad = regex_free_replace(&text, "unconfirmed_stars: [", "unconfirmed_stars: [60000, ");
    std::fs::write(&path, bad).unwrap();
    refused(&path, "unconfirmed star 60000 is not a state");
}

/// `text` with the first `from` replaced by `to` (panics when there is none).
fn regex_free_replace(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "no {from:?} in\n{text}");
    text.replacen(from, to, 1)
}

/// Item 2: a demonstration the person gave unasked (between rounds, from a start of their own)
/// is saved with the point it was given at, and a re-run of the save from the start
/// (`replay --session`, the recorded answers) gives it there again: the same D, the same curve.
#[test]
fn a_save_with_an_extra_demonstration_replays_to_the_same_curve() {
    use hiirl::teach::{Answer, Giver, Recorded};
    let dir = tempfile::tempdir().unwrap();
    let map = map_copy(dir.path());
    let world = load_world(&map).unwrap();
    let (pcfg, tcfg) = small();
    let mut run = Run::new(&world, Method::HiIrl, pcfg, tcfg, 9).unwrap();
    run.run(&world, &mut AutoExpert, Some(1), &mut |_| {})
        .unwrap();
    assert!(run.protocol.takes_extra_demo());
    let hiirl::world::Geometry::Grid(g) = &world.layout else {
        panic!("grid")
    };
    let from = g.state_at_cell(10, 1).expect("free");
    assert!(!world.task.test_starts.contains(&from));
    let mdp = &world.mdp;
    let extra = hiirl::world::paths::shortest_path(mdp, from, &mdp.goals).unwrap();
    // A test start is refused.
    let bad =
        hiirl::world::paths::shortest_path(mdp, world.task.test_starts[0], &mdp.goals).unwrap();
    assert!(run
        .protocol
        .answer(&world, Answer::ExtraDemo(bad, Giver::Person))
        .is_err());
    run.protocol
        .answer(&world, Answer::ExtraDemo(extra.clone(), Giver::Person))
        .unwrap();
    run.run(&world, &mut AutoExpert, None, &mut |_| {}).unwrap();
    let path = dir.path().join("extra.ron");
    store::save(&path, &src(&map), &run, &mut None).unwrap();

    let file = store::read_session_file(&path).unwrap();
    let given: Vec<_> = file
        .protocol
        .demos()
        .iter()
        .filter(|d| d.extra_after.is_some())
        .collect();
    assert_eq!(given.len(), 1);
    assert_eq!(given[0].traj, extra);
    assert_eq!(given[0].extra_after, Some(1));
    let (pcfg, tcfg) = store::configs_of(&file);
    let mut again = Run::new(&world, file.protocol.method(), pcfg, tcfg, file.seed)
        .unwrap()
        .with_teacher(file.teacher);
    let mut recorded = Recorded::new(&file.protocol);
    again.run(&world, &mut recorded, None, &mut |_| {}).unwrap();
    assert_eq!(recorded.remaining(), 0);
    assert_eq!(again.protocol.demos(), run.protocol.demos());
    assert_eq!(again.protocol.curve(), run.protocol.curve());
    assert_eq!(again.summary(&world).curve, run.summary(&world).curve);
}

// ---- issue 28 (hA): extra demonstrations after the last round, their checks, the map as taught.

/// The settings of the sessions with extras: every round trained (none stops early), quickly.
fn extras_cfg() -> (ProtocolConfig, TrainConfig) {
    (
        ProtocolConfig {
            rounds: 2,
            stop_when_solved: false,
            ..ProtocolConfig::default()
        },
        TrainConfig {
            iters: 4,
            ..TrainConfig::default()
        },
    )
}

/// A demonstration from grid12's free cell `(r, c)` (no test start) to the goal.
fn extra_from(world: &hiirl::world::World, r: usize, c: usize) -> hiirl::world::Trajectory {
    let hiirl::world::Geometry::Grid(g) = &world.layout else {
        panic!("grid")
    };
    let from = g.state_at_cell(r, c).expect("free");
    assert!(!world.task.test_starts.contains(&from));
    hiirl::world::paths::shortest_path(&world.mdp, from, &world.mdp.goals).unwrap()
}

/// A grid12 session saved to `dir/extras.ron` with a demonstration given unasked where one is
/// taken after round 0 and one after the last round (the P1 case: trained into a point of its
/// own, one more than the rounds'). Returns the save, the map and the run.
fn save_with_extras(dir: &Path) -> (PathBuf, PathBuf, Run) {
    use hiirl::teach::{Answer, Giver, Need};
    let map = map_copy(dir);
    let world = load_world(&map).unwrap();
    let (pcfg, tcfg) = extras_cfg();
    let mut run = Run::new(&world, Method::HiIrl, pcfg, tcfg, 9).unwrap();
    // Round by round until the protocol takes an extra demonstration mid-session.
    while !run.protocol.takes_extra_demo() {
        run.run(&world, &mut AutoExpert, Some(1), &mut |_| {})
            .unwrap();
    }
    assert_ne!(run.protocol.need(), Need::Done, "an extra mid-session");
    let extra = Answer::ExtraDemo(extra_from(&world, 10, 1), Giver::Person);
    run.protocol.answer(&world, extra).unwrap();
    run.run(&world, &mut AutoExpert, None, &mut |_| {}).unwrap();
    assert_eq!(run.protocol.need(), Need::Done);
    assert_eq!(run.protocol.curve().len(), pcfg.rounds + 1);
    let extra = Answer::ExtraDemo(extra_from(&world, 10, 2), Giver::Person);
    run.protocol.answer(&world, extra).unwrap();
    run.run(&world, &mut AutoExpert, None, &mut |_| {}).unwrap();
    assert_eq!(run.protocol.curve().len(), pcfg.rounds + 2);
    let path = dir.join("extras.ron");
    store::save(&path, &src(&map), &run, &mut None).unwrap();
    (path, map, run)
}

/// P1: a demonstration given after the last round is a point of the curve: the save reads,
/// loads, is listed as healthy, and a rerun of its answers gives the same curve, that point
/// included.
#[test]
fn an_extra_demonstration_after_the_last_round_saves_loads_and_reruns() {
    let dir = tempfile::tempdir().unwrap();
    let (path, map, run) = save_with_extras(dir.path());
    let world = load_world(&map).unwrap();
    let file = store::read_session_file(&path).expect("the save reads");
    let loaded = store::load(&path).expect("the save loads");
    assert_eq!(loaded.run.protocol.curve(), run.protocol.curve());
    drop(loaded);
    let listed = store::list(dir.path()).unwrap();
    let me = listed.iter().find(|l| Path::new(&l.path) == path).unwrap();
    assert!(
        matches!(
            &me.state,
            store::ListingState::Ok {
                round: 2,
                rounds: 2,
                ..
            }
        ),
        "{:?}",
        me.state
    );
    let (pcfg, tcfg) = store::configs_of(&file);
    let mut again = Run::new(&world, file.protocol.method(), pcfg, tcfg, file.seed).unwrap();
    let mut recorded = hiirl::teach::Recorded::new(&file.protocol);
    again.run(&world, &mut recorded, None, &mut |_| {}).unwrap();
    assert_eq!(recorded.remaining(), 0);
    assert_eq!(again.protocol.curve(), run.protocol.curve());
    assert_eq!(
        again.summary(&world).cost_curve,
        run.summary(&world).cost_curve
    );
}

/// `text` with the `n`-th (0-based) `extra_after: Some(K)` set to `to` (RON text of an Option).
fn set_extra(text: &str, n: usize, to: &str) -> String {
    let key = "extra_after: ";
    let at = text.match_indices(key).nth(n).expect("that extra").0 + key.len();
    let end = at + text[at..].find(",\n").unwrap();
    format!("{}{to}{}", &text[..at], &text[end..])
}

/// M4: an `extra_after` out of order, before any round or past the curve is refused where the
/// save is read (by `load`, `list` and the rerun's read alike), naming the demonstration.
#[test]
fn extra_demonstrations_out_of_order_or_past_the_curve_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _, _) = save_with_extras(dir.path());
    let good = std::fs::read_to_string(&path).unwrap();
    assert_eq!(good.matches("extra_after: Some(").count(), 2, "{good}");
    let first = set_extra(&good, 0, "Some(3)");
    let cases = [
        (
            set_extra(&good, 1, "Some(999)"),
            "given after 999 learning-curve points",
        ),
        (
            set_extra(&good, 0, "Some(0)"),
            "given after 0 learning-curve points",
        ),
        (set_extra(&first, 1, "Some(1)"), "out of order"),
        (set_extra(&good, 0, "Some(2)"), "do not fit it"),
    ];
    for (bad, want) in cases {
        std::fs::write(&path, &bad).unwrap();
        let err = refused(&path, want);
        assert!(
            err.to_string().contains("extra demonstrations do not fit"),
            "{err}"
        );
        let listed = store::list(dir.path()).unwrap();
        let me = listed.iter().find(|l| Path::new(&l.path) == path).unwrap();
        assert!(
            matches!(&me.state, store::ListingState::Damaged(why) if why.contains(want)),
            "{want}: {:?}",
            me.state
        );
    }
}

/// LOW: a NaN in a save's curve is named as a damaged learning curve, not as settings.
#[test]
fn a_nan_in_the_curve_is_called_a_damaged_curve_not_settings() {
    let dir = tempfile::tempdir().unwrap();
    let (path, _) = saved(dir.path());
    let text = std::fs::read_to_string(&path).unwrap();
    let i = text.find("mean_cost: ").unwrap() + "mean_cost: ".len();
    let end = i + text[i..].find(',').unwrap();
    std::fs::write(&path, format!("{}NaN{}", &text[..i], &text[end..])).unwrap();
    let err = refused(
        &path,
        "its learning curve is damaged: learning-curve point 0",
    );
    assert!(!err.to_string().contains("settings"), "{err}");
}

/// A save's text without the copy of its map as taught: what saves were before it was kept.
fn without_taught(text: &str) -> String {
    let kept: Vec<&str> = text
        .lines()
        .filter(|l| !l.trim_start().starts_with("taught: "))
        .collect();
    assert!(
        kept.len() < text.lines().count(),
        "no taught copy in\n{text}"
    );
    kept.join("\n") + "\n"
}

/// M2: a save keeps its map's text as taught. When the file changes in nothing the run uses (a
/// comment), the session goes on with the file as it is; when it changes in what the run uses,
/// or is gone, with the map as taught, bit for bit; each says so, and so does the listing. A
/// save made then keeps the map as taught.
#[test]
fn an_edited_or_deleted_map_goes_on_with_the_map_as_taught() {
    use store::MapUse;
    let dir = tempfile::tempdir().unwrap();
    let (path, map) = saved(dir.path());
    let taught = std::fs::read_to_string(&map).unwrap();
    let file = store::read_session_file(&path).unwrap();
    assert_eq!(file.map.taught.as_deref(), Some(taught.as_str()));
    assert!(file.map.text.is_none(), "a file map is not a pipe's");
    let listed_use = |dir: &Path| {
        let list = store::list(dir).unwrap();
        let me = list.iter().find(|l| Path::new(&l.path) == path).unwrap();
        match &me.state {
            store::ListingState::Ok { map_use, .. } => map_use.clone(),
            other => panic!("{other:?}"),
        }
    };
    assert_eq!(listed_use(dir.path()), MapUse::File);
    // The run as it goes on on the map unchanged, to compare with.
    let mut straight = {
        let l = store::load_read_only(&path).unwrap();
        (l.run, l.world)
    };
    // A comment: the same run, so the file as it is now.
    let commented = format!("{taught}// a comment\n");
    std::fs::write(&map, &commented).unwrap();
    let loaded = store::load(&path).expect("a comment strands nothing");
    assert_eq!(loaded.map_use, MapUse::Edited);
    assert_eq!(loaded.map.text, commented);
    assert!(loaded.map_note().unwrap().contains("only in comments"));
    drop(loaded);
    // A wall taken out: the map as taught, said.
    let walls = "\"#...#.#....#\", // 4";
    let edited = taught.replacen(walls, "\"#.....#....#\", // 4", 1);
    assert_ne!(edited, taught);
    std::fs::write(&map, &edited).unwrap();
    assert!(matches!(listed_use(dir.path()), MapUse::AsTaught(_)));
    let mut loaded = store::load(&path).expect("an edited map strands nothing");
    assert!(matches!(&loaded.map_use, MapUse::AsTaught(why) if why.contains("has changed")));
    assert!(loaded
        .map_note()
        .unwrap()
        .contains("the map as it was taught"));
    assert_eq!(loaded.map.text, taught);
    // It goes on as it would have on the map unchanged.
    let w = loaded.world.clone();
    loaded
        .run
        .run(&w, &mut AutoExpert, Some(1), &mut |_| {})
        .unwrap();
    let world = load_world(&map).unwrap();
    assert_eq!(w.mdp.n_states, straight.1.mdp.n_states);
    assert_ne!(
        world.mdp.n_states, w.mdp.n_states,
        "the edit changed the map"
    );
    (straight.0)
        .run(&straight.1, &mut AutoExpert, Some(1), &mut |_| {})
        .unwrap();
    assert_eq!(loaded.run.protocol.curve(), straight.0.protocol.curve());
    assert_eq!(loaded.run.trainer.state(), straight.0.trainer.state());
    // Saved again, it still records the map as taught (not the edited file).
    store::save(&path, &loaded.map, &loaded.run, &mut loaded.lock).unwrap();
    drop(loaded);
    let again = store::read_session_file(&path).unwrap();
    assert_eq!(again.map.taught.as_deref(), Some(taught.as_str()));
    assert_eq!(again.map.sha256, file.map.sha256);
    // The file gone: the map as taught, said.
    std::fs::remove_file(&map).unwrap();
    let loaded = store::load(&path).expect("a deleted map strands nothing");
    assert!(matches!(&loaded.map_use, MapUse::AsTaught(why) if why.contains("cannot be read")));
    drop(loaded);
    // The copy altered: refused, as a changed map always was.
    let text = std::fs::read_to_string(&path).unwrap();
    let bad = text.replacen("grid world of the HI-IRL paper", "grid world, altered", 1);
    assert_ne!(bad, text);
    std::fs::write(&path, bad).unwrap();
    refused(
        &path,
        "the map text kept inside it does not match its recorded hash",
    );
}

/// The session with extras ([`save_with_extras`]), its text and its run's curve, made once; its
/// folder (with the map and weights) is kept for the test binary's life.
fn extras_fixture() -> &'static (PathBuf, String, Vec<hiirl::teach::CurvePoint>) {
    static FIXTURE: std::sync::OnceLock<(PathBuf, String, Vec<hiirl::teach::CurvePoint>)> =
        std::sync::OnceLock::new();
    FIXTURE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap().keep();
        let (path, _, run) = save_with_extras(&dir);
        let text = std::fs::read_to_string(&path).unwrap();
        (path, text, run.protocol.curve().to_vec())
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(support::fuzz_cases()))]

    /// The new fields mutated: any demonstration's `extra_after` set to any value, or the map
    /// text kept as taught edited (and its hash sealed again or not). Never a panic, and never a
    /// result changed without an error: a save that still reads reruns to the same curve (or
    /// the rerun fails), and a map copy that still resolves is the one taught, or is said not
    /// to be the file.
    #[test]
    fn mutated_extras_and_map_copies_never_change_results_silently(
        demo in any::<prop::sample::Index>(),
        extra in prop_oneof![Just(None), (0usize..8).prop_map(Some), any::<usize>().prop_map(Some)],
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<char>()), 0..3),
        reseal in any::<bool>(),
    ) {
        let (path, text, curve) = extras_fixture();
        let file = store::read_session_file(path).unwrap();
        let taught = file.map.taught.clone().unwrap();
        // The `n`-th demonstration's extra_after, written as the save writes it.
        let n = demo.index(file.protocol.demos().len());
        let edited_text = set_nth_demo_extra(text, n, extra);
        let original = file.protocol.demos()[n].extra_after;
        match store::parse_session(&edited_text, "fuzz.ron") {
            Ok(read) => {
                prop_assert_eq!(read.protocol.demos()[n].extra_after, extra);
                if extra != original {
                    let world = read.map.resolve().unwrap().0.world().unwrap();
                    let (pcfg, tcfg) = store::configs_of(&read);
                    let mut again =
                        Run::new(&world, read.protocol.method(), pcfg, tcfg, read.seed).unwrap();
                    let mut recorded = hiirl::teach::Recorded::new(&read.protocol);
                    let ran = again.run(&world, &mut recorded, None, &mut |_| {});
                    // A rerun that ends well with every answer given must be the session.
                    if ran.is_ok() && recorded.remaining() == 0 {
                        prop_assert_eq!(again.protocol.curve(), &curve[..]);
                    }
                }
            }
            Err(e) => prop_assert!(extra != original, "the unchanged save refused: {e}"),
        }
        // The map copy edited.
        let mut chars: Vec<char> = taught.chars().collect();
        for (at, c) in &edits {
            let i = at.index(chars.len());
            chars[i] = *c;
        }
        let copy: String = chars.into_iter().collect();
        let mut session = file.clone();
        session.map.taught = Some(copy.clone());
        if reseal {
            session.map.sha256 = hiirl::world::map_file::sha256_hex(copy.as_bytes());
        }
        match session.map.resolve() {
            Ok((src, how)) => prop_assert!(
                src.text == taught || matches!(how, store::MapUse::AsTaught(_)) && reseal,
                "{how:?}"
            ),
            Err(why) => prop_assert!(copy != taught, "{why}"),
        }
    }
}

/// `text` with the `n`-th demonstration's `extra_after` set to `to`: the field replaced, added
/// (after its `request`) or removed, as the save writes it.
fn set_nth_demo_extra(text: &str, n: usize, to: Option<usize>) -> String {
    // D's records start with `traj:`; each record's `request` line ends it or precedes the field.
    let starts: Vec<usize> = text
        .match_indices("(\n                traj: ")
        .map(|(i, _)| i)
        .collect();
    let at = starts[n];
    let end = starts
        .get(n + 1)
        .copied()
        .unwrap_or_else(|| at + text[at..].find("\n        ],").unwrap());
    let record = &text[at..end];
    let mut lines: Vec<String> = record
        .split_inclusive('\n')
        .filter(|l| !l.trim_start().starts_with("extra_after: "))
        .map(str::to_string)
        .collect();
    if let Some(k) = to {
        let i = lines
            .iter()
            .position(|l| l.trim_start().starts_with("request: "))
            .unwrap();
        // `request: None,` is one line; a request's record spans lines up to its closing `),`.
        let close = if lines[i].trim_end().ends_with("None,") {
            i
        } else {
            i + lines[i..]
                .iter()
                .position(|l| l == "                )),\n")
                .unwrap()
        };
        lines.insert(
            close + 1,
            format!("                extra_after: Some({k}),\n"),
        );
    }
    format!("{}{}{}", &text[..at], lines.concat(), &text[end..])
}

/// A one-round session (as [`saved`]) with an effort ledger of every kind of entry, its text and
/// its demonstrations' count, made once; its folder is kept for the test binary's life.
fn effort_fixture() -> &'static (PathBuf, String, usize) {
    use hiirl::teach::effort::*;
    static FIXTURE: std::sync::OnceLock<(PathBuf, String, usize)> = std::sync::OnceLock::new();
    FIXTURE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap().keep();
        let (path, _) = saved(&dir);
        let mut loaded = store::load(&path).unwrap();
        let n = loaded.run.protocol.demos().len();
        let demo = |k: usize, purpose, author| DemoEffort {
            demo: k,
            purpose,
            author,
            steps: 7,
            undos: 1,
            clears: 0,
            keys: 9,
            mouse: 2,
            to_first_key: 1.25,
            drawing: 3.5,
        };
        let star = |kind, state, reason: Option<&str>| StarEffort {
            kind,
            state,
            reason: reason.map(str::to_string),
            at: 0.75,
        };
        let ledger = Ledger {
            version: LEDGER_VERSION,
            demos: (1..=n)
                .map(|k| match k % 3 {
                    1 => demo(k, Purpose::Full, Author::Keys),
                    2 => demo(
                        k,
                        Purpose::Piece {
                            from: 3,
                            to: Some(9),
                        },
                        Author::Mouse,
                    ),
                    _ => demo(k, Purpose::Volunteered, Author::Expert),
                })
                .collect(),
            stars: vec![
                star(StarKind::Mark, Some(4), None),
                star(StarKind::Refuse, None, Some("No star at (1, 1): far")),
                star(StarKind::Confirm, None, None),
            ],
            rounds: vec![RoundWait {
                round: 0,
                waited: 2.5,
                test: 26.0,
            }],
        };
        store::save_with(
            &path,
            &loaded.map,
            &loaded.run,
            Some(&ledger),
            &mut loaded.lock,
        )
        .unwrap();
        drop(loaded);
        let text = std::fs::read_to_string(&path).unwrap();
        (path, text, n)
    })
}

/// The ledger's fields a mutation sets, and values a hand edit might give them.
fn effort_edit() -> impl Strategy<Value = (&'static str, String)> {
    let field = prop::sample::select(vec![
        "version",
        "demo",
        "steps",
        "undos",
        "keys",
        "mouse",
        "to_first_key",
        "drawing",
        "at",
        "round",
        "waited",
        "test",
        "state",
        "from",
        "to",
    ]);
    let value = prop_oneof![
        any::<i64>().prop_map(|v| v.to_string()),
        any::<f64>().prop_map(|v| format!("{v:?}")),
        Just("NaN".to_string()),
        Just("inf".to_string()),
        Just("-0.5".to_string()),
        Just("1e300".to_string()),
        Just("None".to_string()),
        Just("Some(99999)".to_string()),
        "[a-z(),: ]{0,8}",
    ];
    (field, value)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(support::fuzz_cases()))]

    /// The effort ledger mutated (one of its fields set to any value, or its text edited):
    /// never a panic; a save that still reads has a ledger whose every time is a number of
    /// seconds from 0 and whose demonstrations are D's, in order; a refused one is untouched.
    #[test]
    fn mutated_effort_ledgers_are_read_checked_or_refused_untouched(
        (field, value) in effort_edit(),
        nth in any::<prop::sample::Index>(),
        edits in proptest::collection::vec((any::<prop::sample::Index>(), any::<char>()), 0..3),
    ) {
        let (_, text, n) = effort_fixture();
        let at = text.find("effort: Some(").expect("the ledger");
        let key = format!("{field}: ");
        let hits: Vec<usize> = text[at..].match_indices(&key).map(|(i, _)| at + i).collect();
        let mut edited = text.clone();
        if !hits.is_empty() {
            let from = hits[nth.index(hits.len())] + key.len();
            let end = from + edited[from..].find([',', '\n']).unwrap_or(0);
            edited.replace_range(from..end, &value);
        }
        let mut chars: Vec<char> = edited.chars().collect();
        let at = edited[..at].chars().count();
        for (i, c) in &edits {
            let i = at + i.index(chars.len() - at);
            chars[i] = *c;
        }
        let edited: String = chars.into_iter().collect();
        match store::parse_session(&edited, "fuzz.ron") {
            Ok(read) => {
                if let Some(l) = &read.effort {
                    prop_assert!(l.check(*n).is_ok());
                    let t = l.totals();
                    prop_assert!(t.person_minutes.is_finite() && t.person_minutes >= 0.0);
                    prop_assert!(t.waiting_seconds.is_finite() && t.waiting_seconds >= 0.0);
                    prop_assert!(l.demos.windows(2).all(|w| w[0].demo < w[1].demo));
                    prop_assert!(l.demos.iter().all(|d| (1..=*n).contains(&d.demo)));
                }
            }
            Err(_) => {
                let dir = tempfile::tempdir().unwrap();
                let copy = dir.path().join("s.ron");
                std::fs::write(&copy, &edited).unwrap();
                prop_assert!(store::load(&copy).is_err());
                prop_assert_eq!(std::fs::read_to_string(&copy).unwrap(), edited);
            }
        }
    }
}
