//! The person's effort (issue 30): the ledger `teach` records through `App::update` on a manual
//! clock, its save (old saves unchanged, a damaged ledger refused untouched), `--load` and
//! `replay` carrying it on, `hiirl effort` in text, JSON and CSV, and `hiirl sessions`' columns.

use crate::support::tui::{key, mouse, stuck_plan, trained, world};
use hiirl::teach::effort::{Author, Ledger, ManualClock, Purpose, StarKind};
use hiirl::teach::{Method, ProtocolConfig, ProtocolVariant};
use hiirl::tui::app::{App, Screen};
use hiirl::tui::event::Event;
use hiirl::world::{paths, Geometry, StateId, World};
use ratatui::crossterm::event::{KeyCode, MouseButton, MouseEventKind};
use std::path::Path;
use std::process::Command;
use std::sync::Arc;
use std::time::Duration;

/// A grid12 App under `--protocol paper` (its requests are pinned) on a manual clock.
fn app(clock: &Arc<ManualClock>) -> App {
    let w = world("grid12");
    let cfg = ProtocolConfig {
        protocol: ProtocolVariant::Paper,
        ..ProtocolConfig::for_world(&w)
    };
    let mut app = App::with_config(w, Method::HiIrl, cfg, 1, false);
    let _ = app.update(Event::Resize(100, 30));
    app.set_clock(Arc::clone(clock) as Arc<dyn hiirl::teach::effort::Clock>);
    app
}

/// The arrow key of a grid action.
fn arrow(a: u8) -> KeyCode {
    match a {
        1 => KeyCode::Up,
        2 => KeyCode::Down,
        3 => KeyCode::Left,
        _ => KeyCode::Right,
    }
}

/// Where a state's cell is on screen.
fn cell_xy(app: &App, s: StateId) -> (u16, u16) {
    let Geometry::Grid(g) = &app.world().layout else {
        panic!("grid map expected")
    };
    let (r, c) = g.cell_of(s);
    app.geometry()
        .expect("fits")
        .screen_of_cell(r as usize, c as usize)
}

/// Key in the expert's path from the draft's end to `targets`; the keys pressed.
fn key_path(app: &mut App, targets: &[StateId]) -> usize {
    let from = app.draft().expect("drawing").traj.last();
    let path = paths::shortest_path(&app.world().mdp, from, targets).expect("reachable");
    for &a in &path.actions {
        let _ = app.update(key(arrow(a)));
    }
    path.actions.len()
}

/// A whole scripted session's ledger: the full demonstration by keys (one undo), stars by
/// clicks (one refused, one removed), a round, a request drawn by mouse, one answered by `e`.
fn scripted() -> (App, Ledger) {
    let clock = Arc::new(ManualClock::default());
    let mut app = app(&clock);
    let w: Arc<World> = world("grid12");
    let tick = |s: u64| clock.advance(Duration::from_millis(s));
    tick(2000); // the request shown, 2 s before the first key
    let goals = w.mdp.goals.clone();
    // The path's first step, undone, then the whole path.
    let first = paths::shortest_path(&w.mdp, w.mdp.start, &goals)
        .unwrap()
        .actions[0];
    let _ = app.update(key(arrow(first)));
    let _ = app.update(key(KeyCode::Backspace));
    let mut keys = 2 + key_path(&mut app, &goals);
    tick(3000);
    let _ = app.update(key(KeyCode::Enter));
    keys += 1;
    assert_eq!(app.screen(), Screen::Marking);
    tick(1000);
    let path = app.protocol().demos()[0].traj.states.clone();
    let (star, far) = (path[6], paths_far_from(&w, &path));
    for s in [star, far, path[12], path[12]] {
        let (x, y) = cell_xy(&app, s);
        let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
        let _ = app.update(mouse(MouseEventKind::Up(MouseButton::Left), x, y));
        tick(500);
    }
    let _ = app.update(key(KeyCode::Enter));
    assert_eq!(app.screen(), Screen::Training);
    tick(4000);
    let _ = app.update(trained(&w, 0, stuck_plan(&w)));
    let Screen::Drawing { request: Some(r) } = app.screen() else {
        panic!("a request: {:?}", app.screen())
    };
    // The request by a mouse stroke: down on its start, one drag per step.
    tick(1500);
    let to = r.to.map_or(goals.clone(), |t| vec![t]);
    let route = paths::shortest_path(&w.mdp, r.from, &to).unwrap();
    for (i, &s) in route.states.iter().enumerate() {
        let (x, y) = cell_xy(&app, s);
        let kind = if i == 0 {
            MouseEventKind::Down(MouseButton::Left)
        } else {
            MouseEventKind::Drag(MouseButton::Left)
        };
        let _ = app.update(mouse(kind, x, y));
    }
    tick(2500);
    let _ = app.update(key(KeyCode::Enter));
    assert!(matches!(app.screen(), Screen::Drawing { request: Some(_) }));
    tick(700);
    let _ = app.update(hiirl_key('e'));
    assert_eq!(keys, app.ledger().demos[0].keys);
    let ledger = app.ledger().clone();
    (app, ledger)
}

fn hiirl_key(c: char) -> Event {
    crate::support::tui::ch(c)
}

/// A free cell more than the snap reach (1 cell, or the map's tolerance) from every state of
/// `path` (a star there is refused).
fn paths_far_from(w: &World, path: &[StateId]) -> StateId {
    let Geometry::Grid(g) = &w.layout else {
        panic!("grid")
    };
    let reach = i64::from(w.settings.subgoal_tolerance.unwrap_or(0)).max(1);
    (0..w.mdp.n_states as StateId)
        .find(|&s| {
            let (r, c) = g.cell_of(s);
            path.iter().all(|&p| {
                let (pr, pc) = g.cell_of(p);
                (i64::from(pr) - i64::from(r))
                    .abs()
                    .max((i64::from(pc) - i64::from(c)).abs())
                    > reach
            })
        })
        .expect("a far cell")
}

#[test]
fn teach_records_every_demonstration_star_and_wait() {
    let (app, l) = scripted();
    let d = app.protocol().demos();
    assert_eq!(l.demos.len(), 3, "{l:#?}");
    let first = &l.demos[0];
    assert_eq!(
        (first.demo, first.purpose, first.author),
        (1, Purpose::Full, Author::Keys)
    );
    assert_eq!(first.steps, d[0].traj.len());
    assert_eq!((first.to_first_key, first.drawing), (2.0, 3.0));
    assert_eq!((first.undos, first.clears, first.mouse), (1, 0, 0));
    let second = &l.demos[1];
    let r = d[1].request.as_ref().expect("it answered a request");
    assert_eq!(
        second.purpose,
        Purpose::Piece {
            from: r.from,
            to: r.to
        }
    );
    assert_eq!(second.author, Author::Mouse);
    assert_eq!(
        (second.steps, second.mouse, second.keys),
        (d[1].traj.len(), d[1].traj.len() + 1, 1)
    );
    assert_eq!((second.to_first_key, second.drawing), (1.5, 2.5));
    let third = &l.demos[2];
    assert_eq!(
        (third.author, third.keys, third.to_first_key, third.drawing),
        (Author::Expert, 1, 0.7, 0.0)
    );
    let kinds: Vec<StarKind> = l.stars.iter().map(|s| s.kind).collect();
    use StarKind::*;
    assert_eq!(kinds, [Mark, Refuse, Mark, Unmark, Confirm]);
    assert!(l.stars[1]
        .reason
        .as_deref()
        .is_some_and(|r| r.starts_with("No star at")));
    let at: Vec<f64> = l.stars.iter().map(|s| s.at).collect();
    assert_eq!(
        at,
        [1.0, 1.5, 2.0, 2.5, 3.0],
        "the last: the seconds spent marking"
    );
    assert_eq!(l.rounds.len(), 1);
    assert_eq!(l.rounds[0].round, 0);
    assert_eq!(l.rounds[0].waited, 4.0);
    let shown = app.protocol().curve()[0].eval.mean_cost;
    assert_eq!(l.rounds[0].test, shown);
    let t = l.totals();
    assert_eq!((t.person_demos, t.expert_demos, t.requests), (2, 1, 2));
    assert_eq!(t.marking_seconds, 3.0);
    assert_eq!(t.waiting_seconds, 4.0);
    assert!((t.person_minutes - (2.0 + 3.0 + 1.5 + 2.5 + 0.7 + 3.0) / 60.0).abs() < 1e-9);
}

/// A session with a ledger, saved with `save_with` from a tabular run of grid12 in `dir`.
fn saved_with_ledger(dir: &Path, ledger: Option<&Ledger>) -> std::path::PathBuf {
    let map = Path::new(env!("CARGO_MANIFEST_DIR")).join("maps/grid12.ron");
    let src = hiirl::store::MapSource::read(&map).unwrap();
    let w = src.world().unwrap();
    let mut pcfg = ProtocolConfig::for_world(&w);
    pcfg.rounds = 2;
    let mut tcfg =
        hiirl::irl::irlff::TrainConfig::for_world_net(&w, hiirl::irl::net::NetKind::Tabular);
    tcfg.iters = 2;
    let mut run = hiirl::teach::driver::Run::new(&w, Method::HiIrl, pcfg, tcfg, 1).unwrap();
    run.run_own(&w, None, &mut |_| {}).unwrap();
    let path = dir.join("saves/e.ron");
    hiirl::store::save_with(&path, &src, &run, ledger, &mut None).unwrap();
    path
}

/// A ledger that fits a session of `n` demonstrations: the scripted one, renumbered.
fn ledger_for(n: usize) -> Ledger {
    let (_, mut l) = scripted();
    l.demos.truncate(n);
    l
}

fn hiirl_at(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_hiirl"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run hiirl")
}

#[test]
fn a_ledger_round_trips_and_old_saves_stay_byte_identical() {
    let dir = tempfile::tempdir().unwrap();
    let plain = saved_with_ledger(dir.path(), None);
    let before = std::fs::read_to_string(&plain).unwrap();
    assert!(!before.contains("effort"), "no ledger, no field");
    let mut loaded = hiirl::store::load(&plain).unwrap();
    assert!(loaded.effort.is_none());
    hiirl::store::save_with(
        &plain,
        &loaded.map,
        &loaded.run,
        loaded.effort.as_ref(),
        &mut loaded.lock,
    )
    .unwrap();
    drop(loaded);
    assert_eq!(std::fs::read_to_string(&plain).unwrap(), before);
    let n = hiirl::store::read_session_file(&plain)
        .unwrap()
        .protocol
        .demos()
        .len();
    let ledger = ledger_for(n.min(3));
    let other = tempfile::tempdir().unwrap();
    let path = saved_with_ledger(other.path(), Some(&ledger));
    let text = std::fs::read_to_string(&path).unwrap();
    let mut loaded = hiirl::store::load(&path).unwrap();
    assert_eq!(loaded.effort.as_ref(), Some(&ledger));
    hiirl::store::save_with(
        &path,
        &loaded.map,
        &loaded.run,
        loaded.effort.as_ref(),
        &mut loaded.lock,
    )
    .unwrap();
    drop(loaded);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
    // replay --load goes on with it; a rerun with its own learner saved elsewhere keeps it.
    crate::support::assert_ok(&hiirl_at(
        other.path(),
        &["replay", "--load", "saves/e.ron", "--rounds", "0"],
    ));
    let kept = hiirl::store::read_session_file(&path).unwrap();
    assert_eq!(kept.effort.as_ref(), Some(&ledger));
    crate::support::assert_ok(&hiirl_at(
        other.path(),
        &["replay", "--session", "saves/e.ron", "--save", "r"],
    ));
    let rerun = hiirl::store::read_session_file(&other.path().join("saves/r.ron")).unwrap();
    assert_eq!(rerun.effort.as_ref(), Some(&ledger));
}

#[test]
fn a_damaged_ledger_is_refused_and_left_untouched() {
    let dir = tempfile::tempdir().unwrap();
    let n = {
        let p = saved_with_ledger(dir.path(), None);
        hiirl::store::read_session_file(&p)
            .unwrap()
            .protocol
            .demos()
            .len()
    };
    let path = saved_with_ledger(dir.path(), Some(&ledger_for(n.min(3))));
    let text = std::fs::read_to_string(&path).unwrap();
    for (from, to, why) in [
        (
            "effort: Some((\n        version: 1,",
            "effort: Some((\n        version: 2,",
            "effort ledger version 2 is not supported",
        ),
        (
            "to_first_key: 2.0",
            "to_first_key: -2.0",
            "its seconds must be numbers",
        ),
        ("demo: 1,", "demo: 99,", "names demonstration 99"),
        ("waited: 4.0", "waited: inf", "round wait 1"),
    ] {
        assert!(text.contains(from), "{from}");
        let bad = text.replacen(from, to, 1);
        std::fs::write(&path, &bad).unwrap();
        let err = hiirl::store::load(&path)
            .err()
            .expect("refused")
            .to_string();
        assert!(err.contains(why), "{to}: {err}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), bad, "untouched");
        let out = hiirl_at(dir.path(), &["effort", "saves/e.ron"]);
        assert_eq!(out.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&out.stderr).contains(why));
    }
}

#[test]
fn hiirl_effort_gives_rows_and_totals_in_text_json_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let old = saved_with_ledger(dir.path(), None);
    std::fs::rename(&old, dir.path().join("saves/old.ron")).unwrap();
    let n = hiirl::store::read_session_file(&dir.path().join("saves/old.ron"))
        .unwrap()
        .protocol
        .demos()
        .len();
    let ledger = ledger_for(n.min(3));
    saved_with_ledger(dir.path(), Some(&ledger));
    let text = hiirl_at(dir.path(), &["effort", "saves/old.ron", "saves/e.ron"]);
    crate::support::assert_ok(&text);
    let text = String::from_utf8_lossy(&text.stdout).to_string();
    assert!(text.contains("saves/old.ron: no effort recorded"), "{text}");
    assert!(
        text.contains("Given by you") && text.contains("Your time"),
        "{text}"
    );
    assert!(
        !text.contains("star confirm"),
        "star rows only with --stars: {text}"
    );
    let stars = hiirl_at(dir.path(), &["effort", "saves/e.ron", "--stars"]);
    assert!(String::from_utf8_lossy(&stars.stdout).contains("star confirm"));
    let json = hiirl_at(
        dir.path(),
        &["effort", "--json", "saves/old.ron", "saves/e.ron"],
    );
    let doc: serde_json::Value = serde_json::from_slice(&json.stdout).unwrap();
    assert_eq!(doc[0]["save"], "saves/old.ron");
    assert!(doc[0]["effort"].is_null() && doc[0]["totals"].is_null());
    let back: Ledger = serde_json::from_value(doc[1]["effort"].clone()).unwrap();
    assert_eq!(back, ledger);
    assert_eq!(
        doc[1]["totals"]["person_demos"],
        ledger.totals().person_demos
    );
    assert_eq!(doc[1]["effort"]["demos"][0]["author"], "keys");
    assert_eq!(doc[1]["effort"]["demos"][0]["purpose"], "full");
    let csv = hiirl_at(
        dir.path(),
        &["effort", "--csv", "--stars", "saves/old.ron", "saves/e.ron"],
    );
    crate::support::assert_ok(&csv);
    let csv = String::from_utf8_lossy(&csv.stdout).to_string();
    let fields = |line: &str| {
        let mut quoted = false;
        1 + line
            .chars()
            .filter(|&c| {
                quoted ^= c == '"';
                c == ',' && !quoted
            })
            .count()
    };
    let lines: Vec<&str> = csv.lines().collect();
    let width = fields(lines[0]);
    assert_eq!(width, 21);
    assert!(lines.iter().all(|l| fields(l) == width), "{csv}");
    let rows = |kind: &str| {
        lines
            .iter()
            .filter(|l| l.split(',').nth(1) == Some(kind))
            .count()
    };
    assert_eq!(
        (rows("none"), rows("demo"), rows("star"), rows("total")),
        (1, ledger.demos.len(), ledger.stars.len(), 1)
    );
    // Not a save: a clear error, exit 1.
    let out = hiirl_at(dir.path(), &["effort", "nothing.ron"]);
    assert_eq!(out.status.code(), Some(1));
    // sessions: minutes and waiting seconds, `-` without a ledger.
    let listed = hiirl_at(dir.path(), &["sessions"]);
    let listed = String::from_utf8_lossy(&listed.stdout).to_string();
    assert!(
        listed.lines().next().unwrap().ends_with("minutes  waiting"),
        "{listed}"
    );
    let t = ledger.totals();
    let row = listed.lines().find(|l| l.contains("saves/e.ron")).unwrap();
    assert!(
        row.ends_with(&format!(
            "{:.1}  {:>7}",
            t.person_minutes,
            format!("{:.0} s", t.waiting_seconds)
        )),
        "{listed}"
    );
    let row = listed
        .lines()
        .find(|l| l.contains("saves/old.ron"))
        .unwrap();
    assert!(row.ends_with("-        -"), "{listed}");
}
