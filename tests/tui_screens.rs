//! What a person sees at the terminal sizes people use (80x24, 120x45, 200x60): the world
//! scaled to fit, the mouse following the scale, the chart, the counters, the test rollouts,
//! the finish offer, the summary and click-to-drive on the parking lot.

/// The TUI on Algorithm 1 as written (`--protocol paper`), whose requests these tests pin.
fn paper_app(world: Arc<World>, method: Method, seed: u64, auto: bool) -> App {
    let cfg = hiirl::teach::ProtocolConfig {
        protocol: hiirl::teach::ProtocolVariant::Paper,
        ..hiirl::teach::ProtocolConfig::for_world(&world)
    };
    let mut app = App::with_config(world, method, cfg, seed, auto);
    // The effort ledger's times by a clock that stands still: the summary's figures are fixed.
    app.set_clock(Arc::new(hiirl::teach::effort::ManualClock::default()));
    app
}

use crate::support::tui::{ch, draw, expert_plan, key, mouse, stuck_plan, trained, world};
use hiirl::irl::SoftPlan;
use hiirl::teach::{Method, Need};
use hiirl::tui::app::{App, Effect, Screen};
use hiirl::tui::event::{Event, WorkerMsg};
use hiirl::tui::geometry::ViewKind;
use hiirl::tui::kit::theme::Theme;
use hiirl::world::paths::{self};
use hiirl::world::{Geometry, StateId, World};
use ratatui::buffer::Buffer;
use ratatui::crossterm::event::{KeyCode, MouseButton, MouseEventKind};
use ratatui::layout::Rect;
use std::sync::Arc;

/// The sizes every screen is checked at.
const SIZES: [(u16, u16); 3] = [(80, 24), (120, 45), (200, 60)];

fn app_at(name: &str, w: u16, h: u16) -> App {
    let mut app = paper_app(world(name), Method::HiIrl, 1, false);
    let _ = app.update(Event::Resize(w, h));
    app
}

fn grid_state(world: &World, r: usize, c: usize) -> Option<StateId> {
    let Geometry::Grid(g) = &world.layout else {
        panic!("grid map expected")
    };
    g.state_at_cell(r, c)
}

/// Whether every terminal cell of grid cell `(r, c)` is drawn as wall.
fn is_wall_block(buf: &Buffer, app: &App, r: usize, c: usize) -> bool {
    let rect = app.geometry().expect("fits").cell_rect(r, c);
    rect.positions()
        .all(|p| buf[p].symbol() == "█" && buf[p].fg == Theme::dark().wall)
}

/// The world fills the screen: each map and size is snapshotted, and on grids a cell spans
/// `2k x k` terminal cells for the largest k that fits (worked out by hand per size).
#[test]
fn world_fills_the_screen_at_each_size() {
    // (map, size, grid rows per cell or parking pixels per column; None: too small).
    let want: [(&str, [Option<usize>; 3]); 3] = [
        ("grid12", [Some(1), Some(3), Some(4)]),
        ("grid32", [None, Some(1), Some(1)]),
        // Parking at 80x24: 8, not 7, since the status bar keeps two rows for its message.
        ("parking", [Some(8), Some(4), Some(3)]),
    ];
    for (name, scales) in want {
        for ((w, h), scale) in SIZES.into_iter().zip(scales) {
            let app = app_at(name, w, h);
            let t = draw(&app, w, h);
            insta::assert_snapshot!(format!("layout_{name}_{w}x{h}"), t.backend());
            let Some(k) = scale else {
                assert!(app.geometry().is_none(), "{name} at {w}x{h} should not fit");
                continue;
            };
            let geom = app
                .geometry()
                .unwrap_or_else(|| panic!("{name} at {w}x{h}"));
            match geom.kind {
                ViewKind::Grid { scale, .. } => {
                    assert_eq!(scale, k, "{name} at {w}x{h}");
                    assert_eq!(geom.cell_size(), Some((2 * k as u16, k as u16)));
                    let buf = t.backend().buffer();
                    let w = world(name);
                    // A wall with a free cell to its right, and one with a free cell below.
                    let (rows, cols) = match &w.layout {
                        Geometry::Grid(g) => (g.rows, g.cols),
                        _ => unreachable!(),
                    };
                    let cells = || (0..rows - 1).flat_map(|r| (0..cols - 1).map(move |c| (r, c)));
                    let wall = |r, c| grid_state(&w, r, c).is_none();
                    let (r, c) = cells()
                        .find(|&(r, c)| wall(r, c) && !wall(r, c + 1))
                        .expect("a wall beside a free cell");
                    assert!(is_wall_block(buf, &app, r, c), "{name} {w:?}");
                    let free = geom.cell_rect(r, c + 1);
                    assert_eq!((free.width, free.height), (2 * k as u16, k as u16));
                    assert!(free.positions().all(|p| buf[p].symbol() != "█"));
                    assert_eq!(geom.cell_rect(r, c).right(), free.left());
                    let (r, c) = cells()
                        .find(|&(r, c)| wall(r, c) && !wall(r + 1, c))
                        .expect("a wall above a free cell");
                    assert!(is_wall_block(buf, &app, r, c));
                    let free = geom.cell_rect(r + 1, c);
                    assert!(free.positions().all(|p| buf[p].symbol() != "█"));
                    assert_eq!(geom.cell_rect(r, c).bottom(), free.top());
                }
                ViewKind::Parking { scale, width, .. } => {
                    assert_eq!(scale, k, "{name} at {w}x{h}");
                    assert_eq!(geom.inner.width as usize, width.div_ceil(k));
                }
            }
        }
    }
}

/// A drag along the expert's path, touching each cell at a different corner of its block,
/// draws that path at every scale.
#[test]
fn drag_drawing_follows_the_scale() {
    for name in ["grid12", "grid32"] {
        for (w, h) in SIZES {
            let mut app = app_at(name, w, h);
            let Some(geom) = app.geometry() else {
                continue;
            };
            let world = world(name);
            let Geometry::Grid(g) = &world.layout else {
                panic!("grid")
            };
            let mdp = &world.mdp;
            let path = paths::shortest_path(mdp, mdp.start, &mdp.goals).expect("path");
            let corner = |i: usize, s: StateId| {
                let (r, c) = g.cell_of(s);
                let rect = geom.cell_rect(r as usize, c as usize);
                let (x, y) = match i % 4 {
                    0 => (rect.left(), rect.top()),
                    1 => (rect.right() - 1, rect.bottom() - 1),
                    2 => (rect.right() - 1, rect.top()),
                    _ => (rect.left(), rect.bottom() - 1),
                };
                assert_eq!(geom.cell_at(x, y), Some((r as usize, c as usize)));
                (x, y)
            };
            let (x, y) = corner(1, path.states[0]);
            let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
            for (i, &s) in path.states.iter().enumerate().skip(1) {
                let (x, y) = corner(i, s);
                let _ = app.update(mouse(MouseEventKind::Drag(MouseButton::Left), x, y));
            }
            let _ = app.update(mouse(MouseEventKind::Up(MouseButton::Left), 0, 0));
            let drawn = &app.draft().expect("drawing").traj;
            assert_eq!(drawn.states, path.states, "{name} at {w}x{h}");
        }
    }
}

/// An App on `name` past its first round: the expert's demonstration and stars, then the
/// given plans as training results (requests in between answered by the expert key).
fn after_rounds(name: &str, plans: &[SoftPlan], w: u16, h: u16) -> App {
    let world = world(name);
    let mut app = app_at(name, w, h);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let _ = app.update(key(KeyCode::Enter));
    for (round, plan) in plans.iter().enumerate() {
        assert_eq!(app.protocol().need(), Need::Train, "round {round}");
        let _ = app.update(trained(&world, round, plan.clone()));
        while let Screen::Drawing { request: Some(_) } = app.screen() {
            let _ = app.update(ch('e'));
        }
        let _ = app.update(key(KeyCode::Tab));
    }
    app
}

/// The text of the rows of `area` in `buf`.
fn text_of(buf: &Buffer, area: Rect) -> String {
    let mut s = String::new();
    for y in area.top()..area.bottom() {
        for x in area.left()..area.right() {
            s.push_str(buf[(x, y)].symbol());
        }
        s.push('\n');
    }
    s
}

/// Round markers ("•") in the panels' area.
fn markers(app: &App, buf: &Buffer) -> usize {
    let side = app.geometry().expect("fits").panes.side;
    side.positions().filter(|&p| buf[p].symbol() == "•").count()
}

/// One round: one marker, and the title says the round's steps against the oracle.
#[test]
fn chart_with_one_point() {
    let w = world("grid12");
    let app = after_rounds("grid12", &[expert_plan(&w)], 120, 45);
    assert_eq!(app.protocol().curve().len(), 1);
    let t = draw(&app, 120, 45);
    insta::assert_snapshot!("chart_one_point", t.backend());
    let buf = t.backend().buffer();
    let side = text_of(buf, app.geometry().expect("fits").panes.side);
    let steps = app.protocol().curve()[0].eval.mean_steps;
    let want = format!("{steps:.1} steps, oracle {:.1}", app.oracle());
    assert!(side.contains(&want), "no {want:?} in\n{side}");
    assert_eq!(markers(&app, buf), 1, "{side}");
    // Tick labels on both axes: rounds 0 and 10 at least, and the y axis' 0.
    assert!(side.contains("round") && side.contains("10"), "{side}");
}

/// Several rounds: a marker for each, and the title follows the latest.
#[test]
fn chart_with_several_points() {
    let w = world("grid12");
    let plans = [stuck_plan(&w), expert_plan(&w), expert_plan(&w)];
    let app = after_rounds("grid12", &plans, 120, 45);
    let curve = app.protocol().curve();
    assert_eq!(curve.len(), 3);
    assert!(curve[0].eval.mean_steps > curve[2].eval.mean_steps);
    let t = draw(&app, 120, 45);
    insta::assert_snapshot!("chart_several_points", t.backend());
    let buf = t.backend().buffer();
    assert_eq!(markers(&app, buf), 3);
    let side = text_of(buf, app.geometry().expect("fits").panes.side);
    let want = format!("{:.1} steps, oracle", curve[2].eval.mean_steps);
    assert!(side.contains(&want), "{side}");
    // On a terrain map the chart plots and prints the cost.
    let tw = world("terrain16");
    let app = after_rounds("terrain16", &[expert_plan(&tw)], 120, 45);
    let t = draw(&app, 120, 45);
    let side = text_of(
        t.backend().buffer(),
        app.geometry().expect("fits").panes.side,
    );
    let cost = app.protocol().curve()[0].eval.mean_cost;
    let want = format!("cost {cost:.1}, oracle {:.1}", app.oracle_cost());
    assert!(side.contains(&want), "no {want:?} in\n{side}");
}

/// The title bar and the gauge count rounds the same way ("round r/N", r the round the session
/// is at, N the protocol's limit), before training, during a round and after several.
#[test]
fn round_counters_agree() {
    let w = world("grid12");
    let rounds = paper_app(Arc::clone(&w), Method::HiIrl, 1, false)
        .protocol()
        .config()
        .rounds;
    let plans = [stuck_plan(&w), expert_plan(&w), expert_plan(&w)];
    for n in 0..=plans.len() {
        let app = after_rounds("grid12", &plans[..n], 120, 45);
        let t = draw(&app, 120, 45);
        let screen = text_of(t.backend().buffer(), Rect::new(0, 0, 120, 45));
        let r = app.protocol().round();
        let want = format!("round {r}/{rounds}");
        assert_eq!(
            screen.matches(&want).count(),
            2,
            "{want:?} twice in\n{screen}"
        );
        assert!(
            !screen.contains(&format!("/{} rounds", rounds + 1)),
            "{screen}"
        );
    }
}

/// Before the first step the start's S is drawn, with the agent beside it; on the parking lot
/// (no S, no G drawn) no prompt names them.
#[test]
fn the_start_is_visible() {
    for (w, h) in SIZES {
        let app = app_at("grid12", w, h);
        let geom = app.geometry().expect("fits");
        let Geometry::Grid(g) = &app.world().layout else {
            panic!("grid")
        };
        let (r, c) = g.cell_of(app.world().mdp.start);
        let (x, y) = geom.screen_of_cell(r as usize, c as usize);
        let t = draw(&app, w, h);
        let buf = t.backend().buffer();
        assert_eq!(buf[(x, y)].symbol(), "S", "{w}x{h}");
        assert_eq!(buf[(x + 1, y)].symbol(), "@", "{w}x{h}");
        let app = app_at("parking", w, h);
        let t = draw(&app, w, h);
        let screen = text_of(t.backend().buffer(), Rect::new(0, 0, w, h));
        assert!(!screen.contains("from S"), "{screen}");
        assert!(!app.status().message.contains("from S"));
    }
}

/// `t` draws every test start in grey; after a round `n` walks through the latest evaluation's
/// rollouts, one at a time (each the one the evaluation judged), then hides them.
#[test]
fn test_starts_and_rollouts_in_view() {
    let w = world("grid12");
    let mut app = after_rounds("grid12", &[expert_plan(&w)], 120, 45);
    let _ = app.update(ch('t'));
    assert!(app.view().test_starts);
    let t = draw(&app, 120, 45);
    let buf = t.backend().buffer();
    let Geometry::Grid(g) = &w.layout else {
        panic!("grid")
    };
    let geom = app.geometry().expect("fits");
    let at = |s: StateId| {
        let (r, c) = g.cell_of(s);
        geom.screen_of_cell(r as usize, c as usize)
    };
    let special: Vec<StateId> = [w.mdp.start]
        .into_iter()
        .chain(w.mdp.goals.iter().copied())
        .chain(app.protocol().subgoals().iter().copied())
        .collect();
    for &s in w.task.test_starts.iter().filter(|s| !special.contains(s)) {
        let (x, y) = at(s);
        assert_eq!(
            (buf[(x, y)].symbol(), buf[(x, y)].fg),
            ("○", Theme::dark().test_start.fg.unwrap_or_default())
        );
    }
    let eval = app.protocol().curve().last().expect("a round").eval.clone();
    assert_eq!(app.learned().tests.len(), w.task.test_starts.len());
    for i in 0..w.task.test_starts.len() {
        let _ = app.update(ch('n'));
        assert_eq!(app.view().test_rollout, Some(i));
        let run = &app.learned().tests[i];
        assert_eq!(run.first(), w.task.test_starts[i]);
        assert_eq!(
            run.len(),
            eval.steps[i],
            "the rollout the evaluation judged"
        );
        let msg = &app.status().message;
        assert!(
            msg.starts_with(&format!("Test {}/{} from", i + 1, w.task.test_starts.len())),
            "{msg}"
        );
        let t = draw(&app, 120, 45);
        let buf = t.backend().buffer();
        let (x, y) = at(run.first());
        assert_eq!(buf[(x, y)].symbol(), "T");
        let mid = run.states[run.len() / 2];
        if !special.contains(&mid) {
            let (x, y) = at(mid);
            assert_eq!(buf[(x, y)].symbol(), "◦", "state {mid} of test {i}");
        }
        if i == 1 {
            insta::assert_snapshot!("test_rollout", t.backend());
        }
    }
    let _ = app.update(ch('n'));
    assert_eq!(app.view().test_rollout, None);
    // Before any round there is nothing to show, and the message says so.
    let mut fresh = app_at("grid12", 120, 45);
    let _ = fresh.update(ch('n'));
    assert_eq!(fresh.view().test_rollout, None);
    assert!(fresh.status().message.starts_with("No test rollouts yet"));
}

/// A round that asks for nothing offers to finish; `f` during the next round stops it, and its
/// result ends the session on the summary; the round limit stays what it was.
#[test]
fn finish_offer_ends_the_session_on_the_summary() {
    let w = world("grid12");
    let plans = [stuck_plan(&w), expert_plan(&w)];
    let mut app = after_rounds("grid12", &plans, 120, 45);
    assert!(app.finish_offered());
    assert!(app.training().running, "the next round runs meanwhile");
    assert!(
        app.status().message.contains("f finishes now"),
        "{}",
        app.status().message
    );
    let t = draw(&app, 120, 45);
    insta::assert_snapshot!("finish_offer", t.backend());
    let side = text_of(
        t.backend().buffer(),
        app.geometry().expect("fits").panes.side,
    );
    assert!(side.contains("asked for nothing: f finishes"), "{side}");
    let cmds = app.update(ch('f'));
    assert!(
        cmds.iter().any(|c| matches!(c, Effect::CancelTraining)),
        "{cmds:?}"
    );
    assert_eq!(app.screen(), Screen::Training, "the round reports first");
    let _ = app.update(trained(&w, 2, expert_plan(&w)));
    assert_eq!(app.screen(), Screen::Done);
    assert_eq!(app.protocol().curve().len(), 3);
    // The summary: what was given and asked, the test figure, the time, the save.
    app.set_elapsed(std::time::Duration::from_secs(192));
    let _ = app.update(Event::Worker(WorkerMsg::Saved {
        path: "saves/summary.ron".into(),
        error: None,
    }));
    let t = draw(&app, 120, 45);
    insta::assert_snapshot!("summary", t.backend());
    let screen = text_of(t.backend().buffer(), Rect::new(0, 0, 120, 45));
    let p = app.protocol();
    let partial: Vec<_> = p.demos().iter().filter(|d| d.request.is_some()).collect();
    let partial_steps: usize = partial.iter().map(|d| d.traj.len()).sum();
    let full_steps = p.demos()[0].traj.len();
    for want in [
        "Session summary".to_string(),
        format!("1 ({full_steps} steps, by the expert)"),
        format!("{} ({partial_steps} steps)", partial.len()),
        format!(
            "{} (0 by you, {} by the expert)",
            partial.len(),
            partial.len()
        ),
        format!(
            "{:.1} steps, oracle {:.1}",
            p.curve()[2].eval.mean_steps,
            app.oracle()
        ),
        "3 min 12 s".into(),
        "saves/summary.ron".into(),
    ] {
        assert!(screen.contains(&want), "no {want:?} in\n{screen}");
    }
    // Esc hides the summary to show the map, and shows it again.
    let _ = app.update(key(KeyCode::Esc));
    let hidden = text_of(
        draw(&app, 120, 45).backend().buffer(),
        Rect::new(0, 0, 120, 45),
    );
    assert!(!hidden.contains("Session summary"));
    let _ = app.update(key(KeyCode::Esc));
    assert!(!app.view().summary_hidden);
}

/// The summary gives the verdict on the whole curve in `replay`'s words: a session that reached
/// the oracle and left it again (the last round stuck) ends with "never" and the final ratio,
/// whole at 80x24 as at 120x45; first touch is not called reached.
#[test]
fn the_summary_gives_the_final_ratio_and_the_steps_to_a_stable_oracle() {
    let w = world("grid12");
    let plans = [stuck_plan(&w), expert_plan(&w)];
    let mut app = after_rounds("grid12", &plans, 80, 24);
    let _ = app.update(ch('f'));
    let _ = app.update(trained(&w, 2, stuck_plan(&w)));
    assert_eq!(app.screen(), Screen::Done);
    let curve: Vec<(usize, f64)> = app
        .protocol()
        .curve()
        .iter()
        .map(|p| (p.demo_steps, p.eval.mean_cost))
        .collect();
    let oracle = app.oracle_cost();
    let (touched, _) = curve[1];
    assert!(
        curve[1].1 <= oracle * 1.05 && curve[2].1 > oracle * 1.05,
        "{curve:?}"
    );
    let ratio = curve[2].1 / oracle;
    for (cols, rows) in [(80, 24), (120, 45)] {
        let _ = app.update(Event::Resize(cols, rows));
        let screen = text_of(
            draw(&app, cols, rows).backend().buffer(),
            Rect::new(0, 0, cols, rows),
        );
        for want in [
            format!("Final ratio  {ratio:.2} (more than 5% above the oracle at the end)"),
            format!("Steps to stable oracle  never (within 5% at {touched} steps, then above it)"),
        ] {
            assert!(
                screen.contains(&want),
                "no {want:?} at {cols}x{rows} in\n{screen}"
            );
        }
        assert!(!screen.contains("reached the oracle"), "{screen}");
    }
}

/// `f` between rounds (the tries still animating) finishes at once and asks for a save; `f`
/// when the round asked for help does nothing but say so.
#[test]
fn finish_now_between_rounds_and_not_when_help_is_needed() {
    let w = world("grid12");
    let mut app = app_at("grid12", 120, 45);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let _ = app.update(key(KeyCode::Enter));
    let _ = app.update(trained(&w, 0, expert_plan(&w)));
    assert!(app.finish_offered() && !app.training().running);
    let cmds = app.update(ch('f'));
    assert!(cmds.iter().any(|c| matches!(c, Effect::Save)), "{cmds:?}");
    assert_eq!(app.screen(), Screen::Done);
    assert_eq!(app.protocol().curve().len(), 1);
    let mut app = app_at("grid12", 120, 45);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let _ = app.update(key(KeyCode::Enter));
    let _ = app.update(trained(&w, 0, stuck_plan(&w)));
    assert!(!app.finish_offered());
    let cmds = app.update(ch('f'));
    assert!(cmds.is_empty(), "{cmds:?}");
    assert!(matches!(app.screen(), Screen::Drawing { request: Some(_) }));
    assert!(app.status().message.contains("still needs you"));
}

/// A click on the lot drives the car from where it is to the nearest pose at the clicked place
/// by the expert's shortest path, at every size; one Backspace undoes the drive, and a step
/// after it accepts it.
#[test]
fn parking_click_drives_the_car() {
    let w = world("parking");
    let Geometry::Parking(p) = &w.layout else {
        panic!("parking")
    };
    let mdp = &w.mdp;
    for (sw, sh) in SIZES {
        let mut app = app_at("parking", sw, sh);
        let geom = app.geometry().expect("fits");
        let (cx, cy) = p.center(p.target);
        let (x, y, _) = geom.screen_of_pixel(cx, cy).expect("the bay is on screen");
        let near = geom.poses_near(&w, x, y);
        assert!(!near.is_empty());
        let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
        let _ = app.update(mouse(MouseEventKind::Up(MouseButton::Left), x, y));
        // The bay's pose is among the poses at the click: the car parks there, by the
        // shortest way to the bay.
        assert!(near.iter().any(|&s| mdp.is_goal(s)), "{sw}x{sh}");
        let want = paths::shortest_path(mdp, mdp.start, &mdp.goals).expect("reachable");
        let drawn = app.draft().expect("drawing").traj.clone();
        assert_eq!(drawn, want, "{sw}x{sh}");
        assert!(mdp.is_goal(drawn.last()));
        // The car ends within a terminal cell or so of the click.
        let end = p.pose_of(drawn.last()).expect("pose");
        let (ex, ey) = p.center(end);
        let ViewKind::Parking { scale, .. } = geom.kind else {
            panic!("parking geometry")
        };
        let d = ((ex - cx).powi(2) + (ey - cy).powi(2)).sqrt();
        assert!(
            d <= 3.0 * scale as f32,
            "{d} px from the click at {sw}x{sh}"
        );
        let msg = &app.status().message;
        assert!(
            msg.starts_with("Drove to") && msg.contains("Enter gives it"),
            "{msg}"
        );
        if (sw, sh) == (120, 45) {
            let t = draw(&app, sw, sh);
            insta::assert_snapshot!("parking_click_drive", t.backend());
        }
        let _ = app.update(key(KeyCode::Backspace));
        assert_eq!(
            app.draft().map(|d| d.traj.len()),
            Some(0),
            "the drive is undone"
        );
        // A click on open asphalt: the car goes to the nearest pose there (any heading). The
        // screen as drawn now: a message that wraps onto more rows moves the picture.
        let geom = app.geometry().expect("fits");
        let mut ahead = mdp.start;
        // Far enough ahead to be another terminal cell at the coarsest scale (8 at 80x24).
        for _ in 0..8 {
            ahead = mdp.step(ahead, hiirl::world::parking::FORWARD);
        }
        let (ax, ay) = p.center(p.pose_of(ahead).expect("pose"));
        let (x2, y2, _) = geom.screen_of_pixel(ax, ay).expect("on screen");
        let near2 = geom.poses_near(&w, x2, y2);
        let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x2, y2));
        let there = app.draft().expect("drawing").traj.clone();
        assert!(
            near2.contains(&there.last()) && !there.is_empty(),
            "{sw}x{sh}: {near2:?} {:?} {:?} {}",
            there.last(),
            geom,
            app.status().message
        );
        assert_eq!(
            there,
            paths::shortest_path(mdp, mdp.start, &near2).expect("path")
        );
        let _ = app.update(key(KeyCode::Backspace));
        // Drive, then a key step: Backspace now undoes the step only.
        let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
        let driven = app.draft().map_or(0, |d| d.traj.len());
        let _ = app.update(key(KeyCode::Up));
        let after = app.draft().map_or(0, |d| d.traj.len());
        let _ = app.update(key(KeyCode::Backspace));
        assert_eq!(app.draft().map(|d| d.traj.len()), Some(after - 1));
        assert!(driven > 0 && after >= driven);
    }
}

/// A tall, narrow terminal puts the panels below the world (side by side) when that shows the
/// world larger: grid12 at 100x60 gets 6x3 cells below against 4x2 beside.
#[test]
fn panels_go_below_when_that_shows_the_world_larger() {
    let app = app_at("grid12", 100, 60);
    let geom = app.geometry().expect("fits");
    assert!(geom.panes.below);
    assert_eq!(geom.cell_size(), Some((6, 3)));
    assert!(geom.panes.side.top() >= geom.panes.world.bottom());
    assert_eq!(geom.panes.side.width, 100);
    let t = draw(&app, 100, 60);
    insta::assert_snapshot!("layout_grid12_100x60_below", t.backend());
    let below = text_of(t.backend().buffer(), geom.panes.side);
    for panel in ["Demonstrate", "Training", "Test steps"] {
        assert!(below.contains(panel), "no {panel} in\n{below}");
    }
    // The mouse follows: the start's cell maps back from each of its terminal cells.
    let Geometry::Grid(g) = &app.world().layout else {
        panic!("grid")
    };
    let (r, c) = g.cell_of(app.world().mdp.start);
    let rect = geom.cell_rect(r as usize, c as usize);
    assert!(rect
        .positions()
        .all(|p| geom.cell_at(p.x, p.y) == Some((r as usize, c as usize))));
}

/// The words of `s`, single-spaced (a wrapped message and its one-line text compare equal).
fn words(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The status bar in `status` of `buf` shows all of `message` (wrapped, never cut) on its rows
/// above the key bar, and the key bar fits its row.
fn assert_status_whole(buf: &Buffer, status: Rect, message: &str, at: &str) {
    let rows: Vec<String> = (status.top()..status.bottom())
        .map(|y| text_of(buf, Rect::new(status.x, y, status.width, 1)))
        .collect();
    let (bar, msg_rows) = rows.split_last().expect("a status bar has rows");
    assert_eq!(
        words(&msg_rows.join(" ")),
        words(message),
        "{at}: the message is cut: {rows:#?}"
    );
    assert!(!bar.contains('…'), "{at}: the key bar is cut: {bar:?}");
    assert!(
        bar.contains("? help") || bar.contains("Esc") || bar.contains("Enter"),
        "{at}: the key bar lost its help key: {bar:?}"
    );
}

/// Teach on terrain16 and the parking lot, and the editor, at 80x24, 140x45 and 200x60: through
/// marking, the suggested stars, a request, every round to the summary, the help and the quit
/// question, every message the model holds is on the screen whole, and the key bar fits.
#[test]
fn no_status_message_is_cut_at_any_size() {
    for (w, h) in [(80u16, 24u16), (140, 45), (200, 60)] {
        for name in ["terrain16", "parking"] {
            let wd = world(name);
            let mut app = paper_app(wd.clone(), Method::HiIrl, 1, false);
            let _ = app.update(Event::Resize(w, h));
            let check = |app: &App, what: &str| {
                let Some(geom) = app.geometry() else { return };
                let t = draw(app, w, h);
                let at = format!("{name} {w}x{h} {what}");
                assert_status_whole(
                    t.backend().buffer(),
                    geom.panes.status,
                    &app.status().message,
                    &at,
                );
            };
            check(&app, "start");
            let mut requests = 0;
            for step in 0..60 {
                let what = format!("step {step} {:?}", app.screen());
                match app.screen() {
                    Screen::Drawing { request } => {
                        if request.is_some() {
                            requests += 1;
                            let _ = app.update(key(KeyCode::Right));
                            check(&app, &format!("{what} a step"));
                        }
                        let _ = app.update(ch('e'));
                    }
                    Screen::Marking => {
                        let _ = app.update(ch('g'));
                        check(&app, &format!("{what} g"));
                        let _ = app.update(ch(' '));
                        check(&app, &format!("{what} space"));
                        let _ = app.update(ch('e'));
                        check(&app, &format!("{what} e"));
                        let _ = app.update(key(KeyCode::Enter));
                    }
                    Screen::Training => {
                        let round = app.protocol().curve().len();
                        let plan = if round < 2 {
                            stuck_plan(&wd)
                        } else {
                            expert_plan(&wd)
                        };
                        let _ = app.update(trained(&wd, round, plan));
                    }
                    Screen::PickStart => {
                        let _ = app.update(key(KeyCode::Esc));
                    }
                    Screen::Done => break,
                }
                check(&app, &what);
            }
            assert_eq!(app.screen(), Screen::Done, "{name} {w}x{h}");
            assert!(
                requests > 0 || name == "parking",
                "{name} {w}x{h}: no request seen"
            );
            for e in [ch('n'), ch('t'), key(KeyCode::Esc), ch('h'), ch('p')] {
                let _ = app.update(e);
                check(&app, "done keys");
            }
            let _ = app.update(key(KeyCode::Esc));
            let _ = app.update(ch('q'));
            check(&app, "quit question");
        }
        let mut ed =
            hiirl::tui::editor::Editor::open(std::path::Path::new("maps/terrain16.ron"), (4, 4))
                .expect("opens");
        let _ = ed.update(Event::Resize(w, h));
        let keys = [
            ch('R'),
            ch('8'),
            ch('x'),
            ch('8'),
            key(KeyCode::Enter),
            key(KeyCode::Esc),
            ch('+'),
            ch('~'),
            key(KeyCode::Enter),
            key(KeyCode::Esc),
            ch('S'),
            ch('G'),
            ch('*'),
            ch('T'),
            ch('D'),
            ch('-'),
            ch('u'),
            ch('q'),
        ];
        for (i, e) in keys.into_iter().enumerate() {
            let _ = ed.update(e);
            let Some(geom) = ed.geometry() else { continue };
            let mut t =
                ratatui::Terminal::new(ratatui::backend::TestBackend::new(w, h)).expect("backend");
            t.draw(|f| f.render_widget(&ed, f.area())).expect("draw");
            let at = format!("editor {w}x{h} key {i}");
            let status = match ed.mode() {
                // Under a prompt the first row is the prompt line; its refusal wraps below.
                hiirl::tui::editor::Mode::Prompt(_) => Rect::new(
                    geom.status.x,
                    geom.status.y + 1,
                    geom.status.width,
                    geom.status.height - 1,
                ),
                _ => geom.status,
            };
            assert_status_whole(t.backend().buffer(), status, ed.status_text(), &at);
        }
    }
}

/// One counting of rounds everywhere: `f` during a round ends the session with the title, the
/// gauge, the status message and the summary all naming the last round trained (round 0 the
/// first training), of the same limit.
#[test]
fn round_numbers_agree_after_finishing_early() {
    let w = world("grid12");
    let plans = [stuck_plan(&w), expert_plan(&w)];
    let mut app = after_rounds("grid12", &plans, 120, 45);
    assert!(app.finish_offered() && app.training().running);
    let _ = app.update(ch('f'));
    let _ = app.update(trained(&w, 2, expert_plan(&w)));
    assert_eq!(app.screen(), Screen::Done);
    let last = app.protocol().curve().last().expect("trained").round;
    let limit = app.protocol().config().rounds;
    assert_eq!(last, 2);
    assert_eq!(
        app.status().message,
        format!("Finished after round {last} of {limit}.")
    );
    let screen = text_of(
        draw(&app, 120, 45).backend().buffer(),
        Rect::new(0, 0, 120, 45),
    );
    assert!(
        screen.contains(&format!("round {last}/{limit}")),
        "{screen}"
    );
    assert!(
        screen.contains(&format!("{last} of {limit} (round 0 learned")),
        "{screen}"
    );
    assert!(!screen.contains(&format!("of {}", limit + 1)), "{screen}");
    // With the summary hidden the gauge says the same round.
    let _ = app.update(key(KeyCode::Esc));
    let screen = text_of(
        draw(&app, 120, 45).backend().buffer(),
        Rect::new(0, 0, 120, 45),
    );
    assert_eq!(
        screen.matches(&format!("round {last}/{limit}")).count(),
        2,
        "{screen}"
    );
}

/// Each round's label on the chart's x axis stands under that round's marker (they were 2-3
/// columns off at 0, 1 and 9), at each size.
#[test]
fn chart_round_labels_stand_under_their_markers() {
    let w = world("grid12");
    let plans = [stuck_plan(&w), expert_plan(&w), expert_plan(&w)];
    for (cols, rows) in SIZES {
        let app = after_rounds("grid12", &plans, cols, rows);
        let t = draw(&app, cols, rows);
        let buf = t.backend().buffer();
        let side = app.geometry().expect("fits").panes.side;
        let text = text_of(buf, side);
        if text.contains("By round:") {
            // Too short a pane for an axis (80x24): each round's figure written out instead.
            assert!(
                text.contains("By round: 0:") && text.contains(" 2:26"),
                "{cols}x{rows}:\n{text}"
            );
            continue;
        }
        // The markers' columns, left to right: rounds 0, 1, 2.
        let mut marks: Vec<u16> = side
            .positions()
            .filter(|&p| buf[p].symbol() == "•")
            .map(|p| p.x)
            .collect();
        marks.sort_unstable();
        marks.dedup();
        assert_eq!(marks.len(), 3, "{cols}x{rows}: {marks:?}");
        // The labels are the row under the x axis (the lowest "└─" of the panels).
        let axis = (side.top()..side.bottom())
            .rev()
            .find(|&y| {
                (side.left()..side.right().saturating_sub(1))
                    .any(|x| buf[(x, y)].symbol() == "└" && buf[(x + 1, y)].symbol() == "─")
            })
            .expect("the chart's x axis");
        let row: Vec<&str> = (side.left()..side.right())
            .map(|x| buf[(x, axis + 1)].symbol())
            .collect();
        let mut checked = 0;
        let mut x = 0;
        while x < row.len() {
            let run = row[x..]
                .iter()
                .take_while(|c| c.chars().all(|ch| ch.is_ascii_digit()) && !c.is_empty())
                .count();
            if run == 0 {
                x += 1;
                continue;
            }
            let value: usize = row[x..x + run].concat().parse().expect("a number");
            let centre = side.left() + (x + (run - 1) / 2) as u16;
            if let Some(&m) = marks.get(value) {
                assert_eq!(
                    centre,
                    m,
                    "{cols}x{rows}: label {value} centred at {centre}, its marker at {m}: {:?}",
                    row.concat()
                );
                checked += 1;
            }
            x += run;
        }
        assert!(
            checked >= 2,
            "{cols}x{rows}: labels under markers: {checked} in {:?}",
            row.concat()
        );
    }
}
