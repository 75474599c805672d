//! The teaching TUI without a terminal: screens on ratatui's TestBackend (insta snapshots and
//! cell colour asserts), the scripted grid12 session through `App::update`, and the worker.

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

use crate::support::tui::{
    ch, draw, expert_plan, key, mouse, screen_text, stuck_plan, trained, world,
};
use crate::support::{assert_begins, assert_not_says, assert_says};
use hiirl::teach::{Giver, Method, Need};
use hiirl::tui::app::keys::KEYS;
use hiirl::tui::app::{App, Effect, Mode, Screen};
use hiirl::tui::event::{Event, WorkerMsg};
use hiirl::tui::kit::theme::Theme;
use hiirl::tui::kit::viewport::line_steps;
use hiirl::tui::ui::heatmap::heat_color;
use hiirl::tui::worker::{Job, Worker};
use hiirl::world::paths::{self};
use hiirl::world::{Geometry, StateId, Target, World};
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers, MouseButton, MouseEventKind};
use ratatui::style::Color;
use std::path::Path;
use std::sync::mpsc::channel;
use std::sync::Arc;
use std::time::Duration;

/// A new grid12 (or other) App at 100 x 30 with the given method.
fn app_on(name: &str, method: Method, w: u16, h: u16) -> App {
    let mut app = paper_app(world(name), method, 1, false);
    let _ = app.update(Event::Resize(w, h));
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

fn cell_xy(app: &App, s: StateId) -> (u16, u16) {
    let Geometry::Grid(g) = &app.world().layout else {
        panic!("grid map expected")
    };
    let (r, c) = g.cell_of(s);
    app.geometry()
        .expect("fits")
        .screen_of_cell(r as usize, c as usize)
}

fn state_at(world: &World, r: usize, c: usize) -> StateId {
    let Geometry::Grid(g) = &world.layout else {
        panic!("grid map expected")
    };
    g.state_at_cell(r, c).expect("free cell")
}

/// Draw the expert's path from the draft's start to `targets` with the arrow keys.
fn key_in_expert_path(app: &mut App, targets: &[StateId]) {
    let from = app.draft().expect("drawing").traj.last();
    let path = paths::shortest_path(&app.world().mdp, from, targets).expect("reachable");
    for &a in &path.actions {
        let _ = app.update(key(arrow(a)));
    }
}

#[test]
fn line_steps_are_unit_and_reach_the_end() {
    for (a, b) in [
        ((0, 0), (2, 3)),
        ((5, 5), (1, 2)),
        ((3, 3), (3, 3)),
        ((0, 0), (0, -4)),
    ] {
        let steps = line_steps(a, b);
        assert!(steps
            .iter()
            .all(|&(r, c)| (r as i32).abs() + (c as i32).abs() == 1));
        let end = steps
            .iter()
            .fold(a, |(r, c): (i64, i64), (dr, dc)| (r + dr, c + dc));
        assert_eq!(end, b);
    }
}

#[test]
fn drawing_screen() {
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    for k in [KeyCode::Right, KeyCode::Up] {
        let _ = app.update(key(k));
    }
    // (2, 4) is a wall: refused with a message, the path is unchanged.
    let _ = app.update(key(KeyCode::Right));
    assert_begins(&app.status().message, "Refused");
    assert_eq!(app.draft().map(|d| d.traj.len()), Some(2));
    let t = draw(&app, 100, 30);
    insta::assert_snapshot!("drawing", t.backend());
    // Backspace undoes; Enter before the goal is refused.
    let _ = app.update(key(KeyCode::Backspace));
    assert_eq!(app.draft().map(|d| d.traj.len()), Some(1));
    let _ = app.update(key(KeyCode::Enter));
    assert_begins(&app.status().message, "Not there yet");
    // Walls are drawn as full blocks in the wall colour.
    let wall = t.backend().buffer()[(1, 2)].clone();
    assert_eq!(wall.symbol(), "█");
    assert_eq!(wall.fg, Theme::dark().wall);
}

#[test]
fn marking_screen() {
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(ch('e'));
    assert_eq!(app.screen(), Screen::Marking);
    let w = world("grid12");
    let (x, y) = cell_xy(&app, state_at(&w, 3, 6));
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    let _ = app.update(key(KeyCode::Right));
    let _ = app.update(ch(' '));
    assert_eq!(app.marking().marks.len(), 2);
    let t = draw(&app, 100, 30);
    insta::assert_snapshot!("marking", t.backend());
}

#[test]
fn training_screen() {
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let cmds = app.update(key(KeyCode::Enter));
    assert!(matches!(cmds.as_slice(), [Effect::Train(_)]), "{cmds:?}");
    let _ = app.update(Event::Worker(WorkerMsg::Progress {
        round: 0,
        iter: 30,
        iters: 60,
        nll: 2.5,
        lambda: 214.7,
    }));
    let t = draw(&app, 100, 30);
    insta::assert_snapshot!("training", t.backend());
}

#[test]
fn request_screen() {
    let w = world("grid12");
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let _ = app.update(key(KeyCode::Enter));
    let _ = app.update(trained(&w, 0, stuck_plan(&w)));
    let Screen::Drawing { request: Some(req) } = app.screen() else {
        panic!("a request was expected, got {:?}", app.screen());
    };
    assert_eq!(req.from, w.mdp.start);
    assert_eq!(req.to, Some(state_at(&w, 3, 6)));
    let _ = app.update(key(KeyCode::Tab));
    let _ = app.update(key(KeyCode::Right));
    let t = draw(&app, 100, 30);
    insta::assert_snapshot!("request", t.backend());
}

#[test]
fn help_overlay() {
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(ch('?'));
    assert_eq!(app.mode(), Mode::Help);
    let t = draw(&app, 100, 30);
    insta::assert_snapshot!("help", t.backend());
    let _ = app.update(key(KeyCode::Esc));
    assert!(app.mode() != Mode::Help);
}

/// The help overlay is drawn from the key table: every described binding's label and every
/// line of its help appear, and every key of the table does something the help names.
#[test]
fn help_lists_the_key_table() {
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(ch('?'));
    let t = draw(&app, 100, 30);
    let screen = screen_text(&t);
    for b in KEYS.iter() {
        for line in b.help {
            assert!(screen.contains(line), "help lacks {line:?}");
        }
        if !b.help.is_empty() {
            assert!(screen.contains(b.label), "help lacks {:?}", b.label);
        }
    }
    let described: usize = KEYS.iter().filter(|b| !b.help.is_empty()).count();
    assert!(described >= 15, "only {described} bindings described");
}

/// Keys and clicks after a quit (a paste that ends in Ctrl-C) leave the protocol and the draft
/// as they were: what the quit saves is what the person saw.
#[test]
fn input_after_a_quit_changes_nothing() {
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(Event::Key(KeyEvent::new(
        KeyCode::Char('c'),
        KeyModifiers::CONTROL,
    )));
    assert!(app.should_quit());
    let demos = app.protocol().demos().len();
    let draft = app.draft().cloned();
    for ev in [
        ch('e'),
        key(KeyCode::Up),
        ch('?'),
        ch('q'),
        key(KeyCode::Enter),
    ] {
        let cmds = app.update(ev);
        assert!(cmds.is_empty(), "{cmds:?}");
    }
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), 5, 5));
    assert_eq!(app.protocol().demos().len(), demos);
    assert_eq!(app.draft().cloned(), draft);
    assert_eq!(app.mode(), Mode::Quit);
}

/// The draft's target: a full demonstration must reach the goal; Enter short of it is refused
/// with the target's label, and the automated expert's path there is accepted.
#[test]
fn draft_must_reach_its_target() {
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    assert_eq!(app.draft().map(|d| d.to), Some(Target::Goal));
    let _ = app.update(key(KeyCode::Enter));
    assert_says(&app.status().message, "it must reach the goal");
    assert!(app.protocol().demos().is_empty());
    let goals = app.world().mdp.goals.clone();
    key_in_expert_path(&mut app, &goals);
    assert!(app.status().message.contains("there: press Enter"));
    let _ = app.update(key(KeyCode::Enter));
    assert_eq!(app.protocol().demos().len(), 1);
}

#[test]
fn too_small_terminal() {
    let app = app_on("grid32", Method::HiIrl, 60, 20);
    assert!(app.geometry().is_none());
    let t = draw(&app, 60, 20);
    insta::assert_snapshot!("too_small", t.backend());
    // q still asks, and the question is visible.
    let mut app = app;
    let _ = app.update(ch('q'));
    let text = format!("{:?}", draw(&app, 60, 20).backend());
    assert_says(&text, "Save the session before quitting?");
}

#[test]
fn parking_drawing_screen() {
    let mut app = app_on("parking", Method::HiIrl, 110, 40);
    for k in [KeyCode::Up, KeyCode::Up, KeyCode::Up, KeyCode::Right] {
        let _ = app.update(key(k));
    }
    assert_eq!(app.draft().map(|d| d.traj.len()), Some(4));
    // Backing out of the frame at the start is refused.
    let mut fresh = app_on("parking", Method::HiIrl, 110, 40);
    for _ in 0..20 {
        let _ = fresh.update(key(KeyCode::Down));
    }
    assert_begins(&fresh.status().message, "Refused");
    let t = draw(&app, 110, 40);
    insta::assert_snapshot!("parking_drawing", t.backend());
    // Colours: the bay's outline green, the car magenta, parked cars blue, all in half blocks.
    let w = world("parking");
    let Geometry::Parking(p) = &w.layout else {
        panic!("parking expected")
    };
    let geom = app.geometry().expect("fits");
    let buf = t.backend().buffer();
    let half = |px: f32, py: f32| {
        let (x, y, top) = geom.screen_of_pixel(px, py).expect("on screen");
        let c = &buf[(x, y)];
        if top {
            c.fg
        } else {
            c.bg
        }
    };
    let lot = Theme::dark().lot;
    assert_eq!(half(p.target.x as f32, p.target.y as f32), lot.goal);
    let car = p
        .pose_of(app.draft().expect("drawing").traj.last())
        .expect("pose");
    assert_eq!(half(car.x as f32 + 1.0, car.y as f32 + 1.0), lot.car);
    assert!(buf
        .content()
        .iter()
        .any(|c| c.fg == lot.parked || c.bg == lot.parked));
}

#[test]
fn quit_asks_whether_to_save() {
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(ch('q'));
    assert_eq!(app.mode(), Mode::ConfirmQuit);
    let t = draw(&app, 100, 30);
    insta::assert_snapshot!("quit", t.backend());
    let _ = app.update(key(KeyCode::Esc));
    assert!(app.mode() != Mode::ConfirmQuit && !app.should_quit());
    let _ = app.update(ch('q'));
    let cmds = app.update(ch('y'));
    assert!(app.should_quit());
    assert!(cmds.iter().any(|c| matches!(c, Effect::Save)));
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let cmds = app.update(Event::Key(KeyEvent::new(
        KeyCode::Char('c'),
        KeyModifiers::CONTROL,
    )));
    assert!(app.should_quit());
    assert!(cmds.iter().any(|c| matches!(c, Effect::Quit)));
}

/// SIGTERM, SIGHUP and SIGINT give the commands Ctrl-C gives (stop the round, save, quit), on
/// the drawing screen and during a training round, and the first signal is the one remembered.
/// A round cut short still reports after its iteration: the quit App takes that result, so the
/// protocol that is saved goes with the trained weights.
#[test]
fn signal_quits_and_saves_like_ctrl_c() {
    use hiirl::tui::signals::{SIGHUP, SIGINT, SIGTERM};
    let ctrl_c = Event::Key(KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL));
    let names =
        |cmds: &[Effect]| -> Vec<String> { cmds.iter().map(|c| format!("{c:?}")).collect() };
    for sig in [SIGTERM, SIGHUP, SIGINT] {
        for training in [false, true] {
            let at = |training: bool| {
                let mut app = app_on("grid12", Method::HiIrl, 100, 30);
                if training {
                    let _ = app.update(ch('e'));
                    let _ = app.update(ch('e'));
                    let cmds = app.update(key(KeyCode::Enter));
                    assert!(matches!(cmds.as_slice(), [Effect::Train(_)]), "{cmds:?}");
                }
                app
            };
            let mut by_key = at(training);
            let want = names(&by_key.update(ctrl_c.clone()));
            assert_eq!(want, ["CancelTraining", "Save", "Quit"]);
            assert!(by_key.should_quit() && by_key.signal().is_none());
            let mut by_signal = at(training);
            assert_eq!(by_signal.signal(), None);
            let got = names(&by_signal.update(Event::Signal(sig)));
            assert_eq!(got, want, "signal {sig}, training {training}");
            assert!(by_signal.should_quit());
            assert_eq!(by_signal.signal(), Some(sig));
            // A second signal while saving changes nothing that is saved.
            let _ = by_signal.update(Event::Signal(if sig == SIGTERM { SIGINT } else { SIGTERM }));
            assert_eq!(by_signal.signal(), Some(sig));
            assert_eq!(by_signal.training().running, training);
            if training {
                let w = world("grid12");
                let before = by_signal.protocol().curve().len();
                let cmds = by_signal.update(trained(&w, 0, expert_plan(&w)));
                assert!(cmds.is_empty(), "a quit App starts nothing: {cmds:?}");
                assert!(!by_signal.training().running);
                assert_eq!(by_signal.protocol().curve().len(), before + 1);
            }
        }
    }
}

#[test]
fn heatmap_colours() {
    let w = world("grid12");
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    // Reward = the state id: state 0 is the minimum, the last state the maximum.
    let n = w.mdp.n_states;
    app.set_reward((0..n).map(|s| s as f64).collect());
    let _ = app.update(ch('h'));
    assert!(app.view().heatmap);
    let check = |app: &App, truecolor: bool| {
        let t = draw(app, 100, 30);
        let buf = t.backend().buffer();
        for (s, want) in [
            (0, 0.0),
            (n as StateId - 1, 1.0),
            (30, 30.0 / (n - 1) as f64),
        ] {
            if w.mdp.is_goal(s) {
                continue;
            }
            let (x, y) = cell_xy(app, s);
            // The second column of a cell holds no path or label here, only the colour.
            assert_eq!(buf[(x + 1, y)].bg, heat_color(want, truecolor), "state {s}");
        }
    };
    check(&app, true);
    assert_eq!(heat_color(0.0, true), Color::Rgb(68, 1, 84));
    app.set_truecolor(false);
    check(&app, false);
    assert!(matches!(heat_color(0.7, false), Color::Indexed(_)));
    // Goal cells stay green under the heatmap.
    let goal = w.mdp.goals[0];
    let (x, y) = cell_xy(&app, goal);
    assert_eq!(
        draw(&app, 100, 30).backend().buffer()[(x, y)].bg,
        Color::Green
    );
}

#[test]
fn parking_heatmap_is_drawn() {
    let w = world("parking");
    let mut app = app_on("parking", Method::HiIrl, 110, 40);
    app.set_reward((0..w.mdp.n_states).map(|s| s as f64).collect());
    app.set_heatmap(true);
    let t = draw(&app, 110, 40);
    let heat: usize = t
        .backend()
        .buffer()
        .content()
        .iter()
        .filter(|c| matches!(c.fg, Color::Rgb(..)) || matches!(c.bg, Color::Rgb(..)))
        .count();
    assert!(heat > 200, "only {heat} heat cells");
    // Without truecolor not a single RGB colour is left, on any screen.
    app.set_truecolor(false);
    let mut grid = app_on("grid32", Method::HiIrl, 120, 45);
    grid.set_reward(
        (0..world("grid32").mdp.n_states)
            .map(|s| s as f64)
            .collect(),
    );
    grid.set_heatmap(true);
    grid.set_truecolor(false);
    for a in [&app, &grid] {
        let t = draw(a, 120, 45);
        assert!(t
            .backend()
            .buffer()
            .content()
            .iter()
            .all(|c| !matches!(c.fg, Color::Rgb(..)) && !matches!(c.bg, Color::Rgb(..))));
    }
}

/// A whole grid12 HI-IRL session through `App::update`: a person draws the first demonstration
/// with keys (a refused step and an undo on the way), marks the stars with the mouse, answers
/// the partial requests by a fast mouse drag, the expert key and keys; the expert's policy
/// stands in for training results.
#[test]
fn scripted_grid12_session() {
    let w = world("grid12");
    let mdp = &w.mdp;
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    assert!(app.start().is_empty());
    assert_eq!(app.screen(), Screen::Drawing { request: None });

    // 1. The full demonstration, by keys, with a bump into a wall and an undo.
    let _ = app.update(key(KeyCode::Up));
    let _ = app.update(key(KeyCode::Up));
    let _ = app.update(key(KeyCode::Up)); // (0, 2) is a wall
    assert!(app.status().message.starts_with("Refused"));
    let _ = app.update(key(KeyCode::Backspace));
    let _ = app.update(key(KeyCode::Backspace));
    assert_eq!(app.draft().map(|d| d.traj.len()), Some(0));
    key_in_expert_path(&mut app, &mdp.goals);
    let drawn = app.draft().expect("drawing").traj.clone();
    let _ = app.update(key(KeyCode::Enter));
    assert_eq!(app.screen(), Screen::Marking);

    // 2. The stars, clicked (one clicked twice = removed), in any order.
    let stars = [(9, 10), (3, 6), (2, 2), (6, 9)].map(|(r, c)| state_at(&w, r, c));
    for &s in &stars {
        let (x, y) = cell_xy(&app, s);
        let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
        let _ = app.update(mouse(MouseEventKind::Up(MouseButton::Left), x, y));
    }
    let (x, y) = cell_xy(&app, stars[2]);
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    assert_eq!(app.marking().marks.len(), 3);
    let cmds = app.update(key(KeyCode::Enter));
    let Some(Effect::Train(job)) = cmds.first() else {
        panic!("training should start, got {cmds:?}");
    };
    assert_eq!(job.demos, vec![drawn.clone()]);
    assert!(job.failures.is_empty());
    assert_eq!(app.screen(), Screen::Training);

    // 3. A policy that fails everywhere: four requests (start->1, 1->2, 2->3, 3->goal).
    let _ = app.update(trained(&w, 0, stuck_plan(&w)));
    let Screen::Drawing { request: Some(r1) } = app.screen() else {
        panic!("request expected")
    };
    assert_eq!((r1.from, r1.to), (mdp.start, Some(stars[1])));
    // A fast drag: down on the start, then straight onto star 1; the gap is filled.
    let (x0, y0) = cell_xy(&app, mdp.start);
    let (x1, y1) = cell_xy(&app, stars[1]);
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x0, y0));
    let _ = app.update(mouse(MouseEventKind::Drag(MouseButton::Left), x1, y1));
    let _ = app.update(mouse(MouseEventKind::Up(MouseButton::Left), x1, y1));
    assert_eq!(app.draft().map(|d| d.traj.len()), Some(4));
    let mut givers = vec![Giver::Person];
    let _ = app.update(key(KeyCode::Enter));
    givers.push(Giver::Person);
    // The second request: the expert answers it; any further ones: keys.
    let Screen::Drawing { request: Some(r2) } = app.screen() else {
        panic!(
            "request expected: {:?} {}",
            app.screen(),
            app.status().message
        )
    };
    assert_eq!(r2.from, stars[1]);
    let mut cmds = app.update(ch('e'));
    givers.push(Giver::Expert);
    while let Screen::Drawing { request: Some(r) } = app.screen() {
        let targets = r.to.map_or(mdp.goals.clone(), |t| vec![t]);
        key_in_expert_path(&mut app, &targets);
        cmds = app.update(key(KeyCode::Enter));
        givers.push(Giver::Person);
        assert!(givers.len() < 10);
    }
    // Training waits for the agent's tries to be shown; Tab skips the animation.
    let cmds = if cmds.is_empty() {
        app.update(key(KeyCode::Tab))
    } else {
        cmds
    };
    let Some(Effect::Train(job)) = cmds.first() else {
        panic!("training should start again, got {cmds:?}");
    };
    assert_eq!(job.demos.len(), givers.len());
    assert_eq!(job.failures.len(), givers.len() - 1);

    // 4. From now on the expert's policy: every round succeeds until the protocol is done.
    let mut round = 1;
    while app.protocol().need() == Need::Train {
        let _ = app.update(trained(&w, round, expert_plan(&w)));
        round += 1;
        for _ in 0..40 {
            let _ = app.update(Event::Tick);
        }
        assert!(round < 20, "the protocol should finish");
    }
    assert_eq!(app.screen(), Screen::Done);

    // What reached the protocol.
    let p = app.protocol();
    assert_eq!(p.subgoals(), &[stars[1], stars[3], stars[0]]);
    let got: Vec<Giver> = p.demos().iter().map(|d| d.giver).collect();
    assert_eq!(got, givers);
    assert_eq!(p.demos()[0].traj, drawn);
    assert_eq!(p.demos()[1].traj.states.len(), 5);
    assert!(p.demos()[1..].iter().all(|d| d.request.is_some()));
    assert_eq!(p.curve().len(), p.config().rounds + 1);
    let last = p.curve().last().expect("a curve");
    assert_eq!(last.eval.reached, w.task.test_starts.len());
    let t = draw(&app, 100, 30);
    insta::assert_snapshot!("done", t.backend());
}

/// Watch mode: the automated expert answers on ticks; only training needs the worker.
#[test]
fn watch_mode_answers_by_itself() {
    for method in [Method::HiIrl, Method::Wos, Method::Wr, Method::MaxEnt] {
        watch_to_the_end(method);
    }
}

fn watch_to_the_end(method: Method) {
    let w = world("grid12");
    let mut app = paper_app(Arc::clone(&w), method, 1, true);
    let _ = app.update(Event::Resize(100, 30));
    let mut trains = 0;
    for _ in 0..400 {
        let mut cmds = app.update(Event::Tick);
        while let Some(c) = cmds.pop() {
            if let Effect::Train(job) = c {
                trains += 1;
                cmds.extend(app.update(trained(&w, job.round, expert_plan(&w))));
            }
        }
        if app.screen() == Screen::Done {
            break;
        }
    }
    assert_eq!(app.screen(), Screen::Done, "{method:?}");
    assert!(trains > 0);
    assert!(app
        .protocol()
        .demos()
        .iter()
        .all(|d| d.giver == Giver::Expert));
    if method == Method::HiIrl {
        assert_eq!(app.protocol().subgoals(), w.task.subgoals.as_slice());
    }
    assert_eq!(
        app.protocol().curve().len(),
        app.protocol().config().rounds + 1
    );
}

/// Screen and world coordinates map both ways through the one geometry.
#[test]
fn geometry_round_trips() {
    let app = app_on("grid32", Method::HiIrl, 120, 45);
    let geom = app.geometry().expect("fits");
    for (r, c) in [(0, 0), (31, 31), (16, 27), (5, 15)] {
        let (x, y) = geom.screen_of_cell(r, c);
        assert_eq!(geom.cell_at(x, y), Some((r, c)));
        assert_eq!(geom.cell_at(x + 1, y), Some((r, c)));
    }
    assert_eq!(geom.cell_at(0, 0), None);
    let app = app_on("parking", Method::HiIrl, 120, 45);
    let geom = app.geometry().expect("fits");
    for (px, py) in [(0.0, 0.0), (100.0, 37.0), (255.0, 255.0)] {
        let (x, y, top) = geom.screen_of_pixel(px, py).expect("on screen");
        let (qx, qy) = geom.pixel_at(x, y).expect("inside");
        let scale = match geom.kind {
            hiirl::tui::geometry::ViewKind::Parking { scale, .. } => scale as f32,
            _ => panic!("parking geometry expected"),
        };
        assert!((qx as f32 - px).abs() <= scale);
        assert!((qy as f32 - py).abs() <= 2.0 * scale);
        assert_eq!(top, ((py / scale) as u32).is_multiple_of(2));
    }
    // Clicking on the lot while marking picks the nearest pose with the cursor's heading.
    let mut app = app_on("parking", Method::HiIrl, 120, 45);
    let _ = app.update(ch('e'));
    assert_eq!(app.screen(), Screen::Marking);
    let w = world("parking");
    let target = w.task.subgoals[1];
    let Geometry::Parking(p) = &w.layout else {
        panic!("parking")
    };
    let pose = p.pose_of(target).expect("pose");
    let mut turns = 0;
    while p.pose_of(app.marking().cursor).map(|q| q.heading) != Some(pose.heading) {
        let _ = app.update(key(KeyCode::Right));
        turns += 1;
        assert!(
            turns < 4,
            "the cursor car cannot turn: {}",
            app.status().message
        );
    }
    let (cx, cy) = p.center(pose);
    let (x, y, _) = app
        .geometry()
        .expect("fits")
        .screen_of_pixel(cx, cy)
        .expect("on");
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    let got = p.pose_of(app.marking().cursor).expect("pose");
    assert_eq!(got.heading, pose.heading);
    assert!(
        (got.x - pose.x).abs() <= 8 && (got.y - pose.y).abs() <= 16,
        "{got:?} vs {pose:?}"
    );
    let _ = app.update(ch(' '));
    assert_eq!(app.marking().marks, &[app.marking().cursor]);
}

/// The real training thread trains a round and reports progress and the plan.
#[test]
fn worker_trains_a_round() {
    let w = world("grid12");
    let (tx, rx) = channel();
    let cfg = hiirl::irl::irlff::TrainConfig {
        iters: 5,
        ..hiirl::irl::irlff::TrainConfig::for_world(&w)
    };
    let worker = Worker::spawn(Arc::clone(&w), cfg, 1, tx, Event::Worker).expect("spawn");
    let demo = paths::shortest_path(&w.mdp, w.mdp.start, &w.mdp.goals).expect("path");
    worker.train(Job {
        round: 0,
        demos: vec![demo],
        failures: Vec::new(),
        steady: false,
        guard: Vec::new(),
    });
    let mut progress = 0;
    loop {
        match rx.recv_timeout(Duration::from_secs(120)).expect("a report") {
            Event::Worker(WorkerMsg::Ready { reward }) => assert_eq!(reward.len(), w.mdp.n_states),
            Event::Worker(WorkerMsg::Progress { iter, .. }) => progress = iter,
            Event::Worker(WorkerMsg::Trained { plan, reward, .. }) => {
                assert_eq!(reward.len(), w.mdp.n_states);
                assert_eq!(plan.policy.len(), w.mdp.n_states * 5);
                break;
            }
            other => panic!("unexpected {other:?}"),
        }
    }
    assert_eq!(progress, 5);
    // No demonstrations: an error message, not a crash.
    worker.train(Job {
        round: 1,
        demos: Vec::new(),
        failures: Vec::new(),
        steady: false,
        guard: Vec::new(),
    });
    match rx.recv_timeout(Duration::from_secs(60)).expect("a report") {
        Event::Worker(WorkerMsg::Failed(why)) => assert!(why.contains("no demonstrations")),
        other => panic!("unexpected {other:?}"),
    }
    worker.shutdown();
}

/// A panic inside training becomes a message (the thread survives and refuses later jobs), and
/// the App shows it in the training panel instead of crashing.
#[test]
fn worker_panic_is_reported_not_fatal() {
    fn boom(
        _: &mut hiirl::irl::irlff::Trainer,
        _: &World,
        _: &Job,
        _: &std::sync::atomic::AtomicBool,
        _: &mut dyn FnMut(&hiirl::irl::irlff::IterReport),
    ) -> Result<usize, hiirl::irl::irlff::TrainError> {
        panic!("injected failure")
    }
    let w = world("grid12");
    let (tx, rx) = channel();
    let cfg = hiirl::irl::irlff::TrainConfig::for_world(&w);
    let worker =
        Worker::spawn_with(Arc::clone(&w), cfg, 1, tx, Event::Worker, boom).expect("spawn");
    let job = Job {
        round: 0,
        demos: Vec::new(),
        failures: Vec::new(),
        steady: false,
        guard: Vec::new(),
    };
    worker.train(job.clone());
    worker.train(job);
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let _ = app.update(key(KeyCode::Enter));
    let mut failures = 0;
    while failures < 2 {
        let ev = rx.recv_timeout(Duration::from_secs(60)).expect("a report");
        if let Event::Worker(WorkerMsg::Failed(why)) = &ev {
            assert_says(why, "panicked");
            assert_says(why, "injected failure");
            failures += 1;
        }
        let _ = app.update(ev);
    }
    worker.shutdown();
    assert!(app
        .status()
        .error
        .as_deref()
        .is_some_and(|e| e.contains("injected failure")));
    assert!(!app.training().running);
    let t = draw(&app, 100, 30);
    let text = format!("{:?}", t.backend());
    assert_says(&text, "error: the training thread panicked");
    // r retries: a new training command.
    let cmds = app.update(ch('r'));
    assert!(matches!(cmds.as_slice(), [Effect::Train(_)]), "{cmds:?}");
}

/// Frame rendering speed with the heatmap on (run in release:
/// `cargo test --release --test tui -- --ignored render_benchmark --nocapture`).
#[test]
#[ignore = "a benchmark; run it in release"]
fn render_benchmark() {
    for name in crate::support::BUNDLED {
        let w = world(name);
        for (cols, rows) in [(80, 24), (120, 45), (200, 60)] {
            let t = hiirl::bench::render_frame(&w, cols, rows);
            println!(
                "render {name} {cols}x{rows} with heatmap: {:.3} ms",
                t.as_secs_f64() * 1e3
            );
            if !cfg!(debug_assertions) {
                assert!(t <= Duration::from_millis(5), "{name}: {t:?}");
            }
        }
    }
}

/// Without `--map` the bundled grid12 opens even where `maps/` is not around.
#[test]
fn bundled_map_loads() {
    let w = hiirl::world::map_file::parse_world(hiirl::world::map_file::BUNDLED_GRID12, "bundled")
        .expect("the bundled map is valid");
    assert_eq!(w.name, "grid12");
    let dir = tempfile::tempdir().expect("a temp dir");
    let missing = dir.path().join("nope.ron");
    assert!(hiirl::world::map_file::MapSource::read_or_bundled(&missing).is_err());
}

/// After a round the agent's tries play back: the next round waits for them (Tab skips) and the
/// agent ("@") walks along its path meanwhile.
#[test]
fn rollout_animation_plays_then_training_resumes() {
    let w = world("grid12");
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let _ = app.update(key(KeyCode::Enter));
    let cmds = app.update(trained(&w, 0, expert_plan(&w)));
    assert!(
        cmds.is_empty(),
        "training must wait for the animation: {cmds:?}"
    );
    assert_eq!(app.screen(), Screen::Training);
    for _ in 0..3 {
        assert!(app.update(Event::Tick).is_empty());
    }
    let shown = app.view().anim;
    let first = &app.protocol().last_attempts()[0].traj;
    assert!(shown > 0 && shown < first.states.len());
    let at = first.states[shown - 1];
    let (x, y) = cell_xy(&app, at);
    let t = draw(&app, 100, 30);
    let cell = &t.backend().buffer()[(x, y)];
    assert_eq!((cell.symbol(), cell.fg), ("@", Color::White));
    let cmds = app.update(key(KeyCode::Tab));
    assert!(matches!(cmds.as_slice(), [Effect::Train(_)]), "{cmds:?}");
}

/// Run `cmds` the way the TUI's event loop does (trainings and saves go to the worker).
fn run_cmds(cmds: Vec<Effect>, worker: &Worker, save: &hiirl::tui::worker::SaveJob, app: &App) {
    for cmd in cmds {
        match cmd {
            Effect::Train(job) => worker.train(job),
            Effect::CancelTraining => worker.cancel(),
            Effect::Save => worker.save(hiirl::tui::worker::SaveJob {
                protocol: app.protocol().clone(),
                ..save.clone()
            }),
            Effect::Quit => {}
        }
    }
}

/// Drive a watch-mode App and its real worker until `rounds` rounds are on the curve: worker
/// reports are fed to `update`, and a Tick whenever the worker is quiet.
fn drive_until(
    app: &mut App,
    worker: &Worker,
    rx: &std::sync::mpsc::Receiver<Event>,
    save: &hiirl::tui::worker::SaveJob,
    first: Vec<Effect>,
    rounds: usize,
) {
    run_cmds(first, worker, save, app);
    let deadline = std::time::Instant::now() + Duration::from_secs(120);
    while app.protocol().curve().len() < rounds {
        assert!(
            std::time::Instant::now() < deadline,
            "no round finished: {:?} / {}",
            app.screen(),
            app.status().message
        );
        let ev = rx
            .recv_timeout(Duration::from_millis(5))
            .unwrap_or(Event::Tick);
        let cmds = app.update(ev);
        run_cmds(cmds, worker, save, app);
    }
}

/// Resume `path` in the TUI's App (watch mode) with the real worker, as `teach --load` does,
/// and see the next round train and finish.
fn resume_and_train_one_round(path: &Path) {
    let loaded = hiirl::store::load(path).expect("the save loads");
    let world = Arc::new(loaded.world);
    let before = loaded.run.protocol.curve().len();
    let (tx, rx) = channel();
    let save = hiirl::tui::worker::SaveJob {
        path: path.to_path_buf(),
        map: Arc::new(loaded.map),
        protocol: loaded.run.protocol.clone(),
        seed: loaded.run.seed(),
        marks: Vec::new(),
        effort: None,
    };
    let mut app = App::resume(Arc::clone(&world), loaded.run.protocol, true);
    let worker = Worker::spawn_resumed(
        Arc::clone(&world),
        loaded.run.trainer,
        loaded.lock,
        tx,
        Event::Worker,
    )
    .expect("spawn");
    let mut first = app.update(Event::Resize(100, 30));
    first.extend(app.start());
    drive_until(&mut app, &worker, &rx, &save, first, before + 1);
    assert_eq!(app.protocol().curve().len(), before + 1);
    // A round with nothing new keeps the reward (the default protocol) and says so.
    let msg = &app.status().message;
    assert!(
        msg.contains(&format!("Round {before} trained"))
            || msg.contains(&format!("Round {before} kept the reward")),
        "{msg}"
    );
    worker.shutdown();
}

/// `teach --load` of a save made between rounds trains on: a `replay`-made save (whose next
/// step is a training round) and a TUI-made save (the worker's autosave after a round).
#[test]
fn teach_load_trains_the_next_round() {
    let dir = tempfile::tempdir().expect("a temp dir");
    let map = hiirl::store::MapSource::read(Path::new("maps/grid12.ron")).expect("map");
    let w = Arc::new(map.world().expect("world"));
    let tcfg = hiirl::irl::irlff::TrainConfig {
        iters: 4,
        ..hiirl::irl::irlff::TrainConfig::for_world(&w)
    };
    // As `hiirl replay --rounds 2 --save` makes it.
    let pcfg = hiirl::teach::ProtocolConfig::for_world(&w);
    let mut run = hiirl::teach::driver::Run::new(&w, Method::HiIrl, pcfg, tcfg, 3).expect("run");
    run.run(&w, &mut hiirl::teach::AutoExpert, Some(2), &mut |_| {})
        .expect("two rounds");
    assert_eq!(run.protocol.need(), Need::Train, "saved between rounds");
    let replayed = dir.path().join("replayed.ron");
    hiirl::store::save(&replayed, &map, &run, &mut None).expect("save");
    resume_and_train_one_round(&replayed);

    // As the TUI makes it: a watch-mode session autosaved by its worker after round 0.
    let made = dir.path().join("tui.ron");
    let (tx, rx) = channel();
    let mut app = paper_app(Arc::clone(&w), Method::HiIrl, 3, true);
    let worker = Worker::spawn(Arc::clone(&w), tcfg, 3, tx, Event::Worker).expect("spawn");
    let save = hiirl::tui::worker::SaveJob {
        path: made.clone(),
        map: Arc::new(map.clone()),
        protocol: app.protocol().clone(),
        seed: 3,
        marks: Vec::new(),
        effort: None,
    };
    let first = app.start();
    drive_until(&mut app, &worker, &rx, &save, first, 1);
    run_cmds(vec![Effect::Save], &worker, &save, &app);
    loop {
        match rx
            .recv_timeout(Duration::from_secs(60))
            .expect("a save report")
        {
            Event::Worker(WorkerMsg::Saved { error, .. }) => {
                assert_eq!(error, None);
                break;
            }
            _ => continue,
        }
    }
    worker.shutdown();
    resume_and_train_one_round(&made);
}

/// A terrain map draws each class in its own background (RGB and 256-colour), walls and the
/// goal as before, and the legend in the world's bottom border names each class with its cost.
#[test]
fn terrain16_cells_have_their_class_colour_and_the_legend_names_them() {
    use hiirl::tui::kit::terrain::terrain_color;
    let w = world("terrain16");
    let Geometry::Grid(g) = &w.layout else {
        panic!("terrain16 is a grid")
    };
    let class = |name: &str| {
        let k = g
            .terrains
            .iter()
            .position(|t| t.name == name)
            .unwrap_or_else(|| panic!("{name} in terrain16"));
        (k, &g.terrains[k])
    };
    // A mud cell, a river cell and a plain cell, found from the layout (not assumed).
    let of_class = |k: usize| {
        (0..w.mdp.n_states as StateId)
            .find(|&s| {
                g.terrain
                    .get(s as usize)
                    .copied()
                    .flatten()
                    .map(usize::from)
                    == Some(k)
            })
            .expect("a cell of the class")
    };
    let (mud_k, mud) = class("mud");
    let (river_k, river) = class("river");
    let plain = (0..w.mdp.n_states as StateId)
        .find(|&s| g.terrain_of(s).is_none() && !w.mdp.is_goal(s) && s != w.mdp.start)
        .expect("a plain cell");
    let mut app = app_on("terrain16", Method::HiIrl, 100, 30);
    let _ = app.start();
    for truecolor in [true, false] {
        app.set_truecolor(truecolor);
        let t = draw(&app, 100, 30);
        let buf = t.backend().buffer();
        let bg = |s: StateId| {
            let (x, y) = cell_xy(&app, s);
            buf[(x + 1, y)].bg
        };
        let mud_bg = terrain_color(mud, mud_k, truecolor);
        let river_bg = terrain_color(river, river_k, truecolor);
        assert_ne!(mud_bg, river_bg);
        assert_eq!(bg(of_class(mud_k)), mud_bg, "truecolor {truecolor}");
        assert_eq!(bg(of_class(river_k)), river_bg, "truecolor {truecolor}");
        assert_eq!(bg(plain), Color::Reset);
        // The world pane's bottom border: a swatch of each class's colour, then its name and cost.
        let geom = app.geometry().expect("fits");
        let pane = geom.panes.world;
        let y = pane.y + pane.height - 1;
        let row: String = (pane.x..pane.x + pane.width)
            .map(|x| buf[(x, y)].symbol().to_string())
            .collect();
        for (k, t) in g.terrains.iter().enumerate() {
            let label = format!(" {} {}", t.name, t.cost);
            let at = row
                .find(&label)
                .unwrap_or_else(|| panic!("legend lists {label:?}: {row:?}"));
            // The two swatch columns just before the label (ASCII so far: bytes are columns).
            let x = pane.x + row[..at].chars().count() as u16;
            assert_eq!(
                buf[(x - 1, y)].bg,
                terrain_color(t, k, truecolor),
                "{row:?}"
            );
        }
        assert!(
            row.contains(" mud 4 ") && row.contains(" river 20 "),
            "{row:?}"
        );
        assert!(row.ends_with('┘'), "{row:?}");
    }
    // The heatmap still wins where it is on.
    app.set_truecolor(true);
    app.set_reward((0..w.mdp.n_states).map(|s| s as f64).collect());
    let _ = app.update(ch('h'));
    let t = draw(&app, 100, 30);
    let s = of_class(mud_k);
    let (x, y) = cell_xy(&app, s);
    let want = heat_color(s as f64 / (w.mdp.n_states - 1) as f64, true);
    assert_eq!(t.backend().buffer()[(x + 1, y)].bg, want);
}

/// Issue 11's `teach` target: on terrain16 with the tabular reward model, a person who gives
/// the expert's first demonstration (`e`) and the map's stars (`e`, Enter) gets a request for
/// a partial demonstration within three rounds, through `App::update` and the real worker.
#[test]
fn terrain16_tabular_teach_asks_for_help_within_three_rounds() {
    let w = world("terrain16");
    let tcfg = hiirl::irl::irlff::TrainConfig::for_world_net(&w, hiirl::irl::net::NetKind::Tabular);
    let map = hiirl::store::MapSource::read(Path::new("maps/terrain16.ron")).expect("map");
    let dir = tempfile::tempdir().expect("a temp dir");
    let mut app = paper_app(Arc::clone(&w), Method::HiIrl, 0, false);
    let _ = app.update(Event::Resize(100, 30));
    let (tx, rx) = channel();
    let worker = Worker::spawn(Arc::clone(&w), tcfg, 0, tx, Event::Worker).expect("spawn");
    let save = hiirl::tui::worker::SaveJob {
        path: dir.path().join("t.ron"),
        map: Arc::new(map),
        protocol: app.protocol().clone(),
        seed: 0,
        marks: Vec::new(),
        effort: None,
    };
    run_cmds(app.start(), &worker, &save, &app);
    assert_eq!(app.screen(), Screen::Drawing { request: None });
    let _ = app.update(ch('e'));
    assert_eq!(app.screen(), Screen::Marking, "{}", app.status().message);
    let _ = app.update(ch('e'));
    assert_eq!(app.marking().marks, w.task.subgoals);
    let cmds = app.update(key(KeyCode::Enter));
    assert!(matches!(cmds.first(), Some(Effect::Train(_))), "{cmds:?}");
    run_cmds(cmds, &worker, &save, &app);
    let deadline = std::time::Instant::now() + Duration::from_secs(60);
    let request = loop {
        if let Screen::Drawing { request: Some(r) } = app.screen() {
            break r;
        }
        assert!(
            app.protocol().curve().len() <= 3 && app.screen() != Screen::Done,
            "no request in three rounds: {:?}",
            app.status().message
        );
        assert!(
            std::time::Instant::now() < deadline,
            "{}",
            app.status().message
        );
        let ev = rx
            .recv_timeout(Duration::from_millis(5))
            .unwrap_or(Event::Tick);
        // A further full demonstration (if one is asked for) is the expert's too.
        let cmds = match (app.screen(), &ev) {
            (Screen::Drawing { request: None }, Event::Tick) => app.update(ch('e')),
            _ => app.update(ev),
        };
        run_cmds(cmds, &worker, &save, &app);
    };
    worker.shutdown();
    eprintln!(
        "terrain16 tabular: request after {} rounds: {}",
        app.protocol().curve().len(),
        app.status().message
    );
    assert!(app.protocol().curve().len() <= 3);
    assert!(!app.protocol().curve().is_empty());
    assert!(matches!(app.protocol().need(), Need::PartialDemo(_)));
    assert!(!request.attempt.is_empty());
    // The status gives the cost beside the steps, and the task panel asks for the piece.
    assert_says(&app.status().message, "cost ");
    assert_says(&app.status().message, "best ");
    let t = draw(&app, 100, 30);
    let screen = format!("{:?}", t.backend());
    assert_says(&screen, "The agent needs help");
    // The request names the attempt's true cost and the subtask's least cost, which it exceeds
    // (or it missed its target).
    let mdp = &w.mdp;
    let targets = request.to.map_or_else(|| mdp.goals.clone(), |t| vec![t]);
    let best = paths::cost_min(mdp, request.from, &targets).expect("reachable");
    let cost = mdp.path_cost(&request.attempt.states);
    assert!(cost > best || !targets.contains(&request.attempt.last()));
    let said = format!(
        "cost {}, best {}",
        hiirl::tui::kit::terrain::cost_text(cost),
        hiirl::tui::kit::terrain::cost_text(best)
    );
    assert_says(&app.status().message, &said);
}

#[test]
fn costs_are_shown_to_one_decimal_without_a_trailing_zero() {
    assert_eq!(hiirl::tui::kit::terrain::cost_text(41.0), "41");
    assert_eq!(hiirl::tui::kit::terrain::cost_text(40.8333), "40.8");
    assert_eq!(hiirl::tui::kit::terrain::cost_text(0.1 + 0.2), "0.3");
}

/// After the first demonstration the agent's suggested stars are drawn dimmed; `g` marks them
/// all, and a star can still be removed or added one by one before Enter gives them.
#[test]
fn suggested_stars_are_dimmed_accepted_with_g_and_still_editable() {
    let w = world("grid12");
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(ch('e'));
    assert_eq!(app.screen(), Screen::Marking);
    let demos: Vec<_> = app
        .protocol()
        .demos()
        .iter()
        .map(|d| d.traj.clone())
        .collect();
    let want = hiirl::teach::suggest_subgoals(&w, &demos, hiirl::teach::SuggestRule::default());
    assert!(!want.is_empty());
    assert_eq!(app.marking().suggested, want);
    assert!(app.marking().marks.is_empty());
    assert_says(&app.status().message, "g marks them");
    let symbol_at = |app: &App, s: StateId| {
        let (x, y) = cell_xy(app, s);
        let t = draw(app, 100, 30);
        let cell = t.backend().buffer()[(x, y)].clone();
        (
            cell.symbol().to_string(),
            cell.modifier.contains(ratatui::style::Modifier::DIM),
        )
    };
    for &s in &want {
        assert_eq!(symbol_at(&app, s).0, "☆");
    }
    // g marks them all.
    let _ = app.update(ch('g'));
    assert_eq!(app.marking().marks, want);
    for &s in &want {
        assert_eq!(symbol_at(&app, s).0, "★");
    }
    // One removed by a click (dimmed again), one added with Space.
    let (x, y) = cell_xy(&app, want[0]);
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    assert_eq!(app.marking().marks, &want[1..]);
    assert_eq!(symbol_at(&app, want[0]).0, "☆");
    let extra = state_at(&w, 8, 9);
    let (x, y) = cell_xy(&app, extra);
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    assert_eq!(app.marking().marks.len(), want.len());
    let cmds = app.update(key(KeyCode::Enter));
    assert!(matches!(cmds.first(), Some(Effect::Train(_))), "{cmds:?}");
    let mut given = app.protocol().subgoals().to_vec();
    given.sort_unstable();
    let mut expected: Vec<StateId> = want[1..].iter().copied().chain([extra]).collect();
    expected.sort_unstable();
    assert_eq!(given, expected);
}

/// One suggested star marked by `g` reads in the singular; none left to mark says so.
#[test]
fn g_says_one_suggested_subgoal_in_the_singular() {
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(ch('e'));
    let want = app.marking().suggested.clone();
    assert!(!want.is_empty());
    let _ = app.update(ch('g'));
    let (x, y) = cell_xy(&app, want[0]);
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    let _ = app.update(ch('g'));
    assert_begins(&app.status().message, "1 suggested subgoal marked;");
    let _ = app.update(ch('g'));
    assert_says(&app.status().message, "all marked already");
}

/// The marking cursor moves one cell per key, walls included: Down ten times from (0, 0) on
/// terrain16 lands on (10, 0) whatever is there; on a wall Space marks nothing and says why.
#[test]
fn the_marking_cursor_moves_cell_by_cell_over_walls() {
    let w = world("terrain16");
    let mut app = app_on("terrain16", Method::HiIrl, 140, 45);
    let _ = app.update(ch('e'));
    assert_eq!(app.screen(), Screen::Marking);
    let Geometry::Grid(g) = &w.layout else {
        panic!("grid map expected")
    };
    assert_eq!(app.marking().cursor_cell(g), (0, 0));
    let mut walls = 0;
    for r in 1..=10 {
        let _ = app.update(key(KeyCode::Down));
        assert_eq!(app.marking().cursor_cell(g), (r, 0), "after {r} Down");
        if g.state_at_cell(r, 0).is_none() {
            walls += 1;
            let before = app.marking().marks.clone();
            let _ = app.update(ch(' '));
            assert_eq!(app.marking().marks, before, "a star on a wall at ({r}, 0)");
            assert_says(&app.status().message, "is a wall");
        }
    }
    assert!(walls > 0, "the column crosses a wall");
    // On down to a free cell of the demonstration: Space marks it (a star snaps to the
    // demonstration, so the cell is one the expert's path passes).
    let demo = &app.protocol().demos()[0].traj.states;
    let on_path = (11..16)
        .find(|&r| g.state_at_cell(r, 0).is_some_and(|s| demo.contains(&s)))
        .expect("the demonstration passes column 0 below the wall");
    for r in 11..=on_path {
        let _ = app.update(key(KeyCode::Down));
        assert_eq!(
            app.marking().cursor_cell(g),
            (r, 0),
            "after Down to row {r}"
        );
    }
    let _ = app.update(ch(' '));
    assert_eq!(app.marking().marks, vec![state_at(&w, on_path, 0)]);
}

/// In watch mode the drawing and marking keys and the mouse do nothing and say why: the
/// expert's answer would replace what was drawn.
#[test]
fn watch_mode_refuses_drawing_and_says_why() {
    let mut app = paper_app(world("terrain16"), Method::HiIrl, 1, true);
    let _ = app.update(Event::Resize(140, 45));
    assert!(matches!(app.screen(), Screen::Drawing { request: None }));
    for ev in [
        key(KeyCode::Left),
        key(KeyCode::Right),
        ch('d'),
        key(KeyCode::Backspace),
        key(KeyCode::Enter),
    ] {
        let _ = app.update(ev);
        assert_eq!(app.draft().map_or(0, |d| d.traj.len()), 0, "a step drawn");
        assert_begins(&app.status().message, "Watch mode:");
    }
    let (x, y) = cell_xy(&app, state_at(app.world(), 0, 1));
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    let _ = app.update(mouse(MouseEventKind::Drag(MouseButton::Left), x + 2, y));
    assert_eq!(app.draft().map_or(0, |d| d.traj.len()), 0, "a drag drew");
    assert!(app.status().message.starts_with("Watch mode:"));
    // `e` still lets the expert answer at once.
    let _ = app.update(ch('e'));
    assert_eq!(app.screen(), Screen::Marking);
}

/// On a terrain map the round's status and each test rollout are told as costs against the
/// least cost, without steps beside them.
#[test]
fn terrain_figures_are_costs() {
    let w = world("terrain16");
    let mut app = app_on("terrain16", Method::HiIrl, 140, 45);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let _ = app.update(key(KeyCode::Enter));
    let _ = app.update(trained(&w, 0, expert_plan(&w)));
    // The round's own sentence (a request the round raised follows it).
    let msg = app.status().message.clone();
    let msg = msg.split(" The agent").next().unwrap_or_default();
    assert_says(msg, "cost");
    assert_says(msg, "(least");
    assert_not_says(msg, "steps");
    let _ = app.update(ch('n'));
    let msg = app.status().message.clone();
    assert_says(&msg, "at cost");
    assert_says(&msg, "(least");
    assert_not_says(&msg, "steps");
    assert_not_says(&msg, "oracle");
}

/// A click on the parking lot while marking says the cursor car's pose (x, y, heading), and
/// the marking panel talks of poses, not doors.
#[test]
fn parking_marking_tells_the_pose() {
    let mut app = app_on("parking", Method::HiIrl, 120, 45);
    let _ = app.update(ch('e'));
    assert_eq!(app.screen(), Screen::Marking);
    let t = draw(&app, 120, 45);
    let screen = screen_text(&t);
    assert_not_says(&screen, "door");
    assert_says(&screen, "pose of the car");
    let area = app.geometry().expect("fits").panes.world;
    // The first place on the lot a click finds a free pose at.
    let mut msg = String::new();
    'find: for y in area.top() + 1..area.bottom() - 1 {
        for x in (area.left() + 1..area.right() - 1).step_by(3) {
            let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
            let _ = app.update(mouse(MouseEventKind::Up(MouseButton::Left), x, y));
            if app.status().message.starts_with("Cursor car at") {
                msg = app.status().message.clone();
                break 'find;
            }
        }
    }
    assert_begins(&msg, "Cursor car at x ");
    assert_says(&msg, ", y ");
    assert_says(&msg, "facing");
}

/// The loss is told as what it means (a fit to the demonstrations, exact when it is ~0), never
/// as "3.60e-14"; before any report (a resumed session) it says when it comes.
#[test]
fn the_loss_reads_as_a_fit_and_waits_after_a_resume() {
    use hiirl::tui::ui::training::fit_text;
    let exact = fit_text(Some(3.6e-14), Some(2.0));
    assert_says(&exact, "exact");
    assert_not_says(&exact, "e-");
    let down = fit_text(Some(1.25), Some(4.0));
    assert_says(&down, "1.25");
    assert_says(&down, "down from 4.00");
    assert!(fit_text(None, None).contains("once a round trains"));
    let app = app_on("grid12", Method::HiIrl, 120, 45);
    let t = draw(&app, 120, 45);
    let screen = screen_text(&t);
    assert_not_says(&screen, "lambda -");
}

/// On a grid a star snaps to the nearest cell of the demonstration one cell away, and two
/// cells away it is refused; the map's own stars (e) are kept as they are.
#[test]
fn grid_stars_snap_to_the_demonstration() {
    let w = world("grid12");
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(ch('e'));
    assert_eq!(app.screen(), Screen::Marking);
    let demo = app.protocol().demos()[0].traj.clone();
    // (2, 6) is a wall; (4, 5) is beside the path's (3, 5).
    assert!(!demo.states.contains(&state_at(&w, 4, 5)));
    let (x, y) = cell_xy(&app, state_at(&w, 4, 5));
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    assert_eq!(app.marking().marks, &[state_at(&w, 3, 5)]);
    assert_eq!(
        app.status().message,
        "Star 1 moved to (3, 5), the nearest cell of your path (1 marked)."
    );
    // (5, 5) is two rows from the path: refused.
    let (x, y) = cell_xy(&app, state_at(&w, 5, 5));
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    assert_eq!(app.marking().marks.len(), 1);
    assert_begins(
        &app.status().message,
        "No star at (5, 5): a star is a cell of your demonstration",
    );
    let _ = app.update(ch('e'));
    assert_eq!(app.marking().marks, w.task.subgoals);
}

/// A plan that walks the expert's way everywhere but stays put on the test starts: every
/// training try reaches its target while every test task fails.
fn lazy_at_tests_plan(world: &World) -> hiirl::irl::SoftPlan {
    let mut plan = expert_plan(world);
    let n = hiirl::world::N_ACTIONS;
    for &s in &world.task.test_starts {
        for a in 0..n {
            plan.policy[s as usize * n + a] = if a == 0 { 1.0 } else { 0.0 };
        }
    }
    plan
}

/// Item 1's reproduction at 140x45: the 128-step path driven by keys, then a click on each of
/// its two corners and Space. The stars land on poses of the path (before, the clicks gave the
/// cursor's heading-0 poses (x 94, y 26) and (x 94, y 144), off the path), the status line says
/// where they moved, and a click far from the path is refused with the reason.
#[test]
fn parking_stars_snap_to_the_drawn_path() {
    let w = world("parking");
    let Geometry::Parking(p) = &w.layout else {
        panic!("parking expected")
    };
    let mut app = app_on("parking", Method::HiIrl, 140, 45);
    let mut keys = vec![KeyCode::Up; 32];
    keys.push(KeyCode::Right);
    keys.extend([KeyCode::Up; 60]);
    keys.push(KeyCode::Left);
    keys.extend([KeyCode::Up; 34]);
    for k in keys {
        let _ = app.update(key(k));
    }
    let drawn = app.draft().expect("drawing").traj.clone();
    assert_eq!(drawn.len(), 128, "{}", app.status().message);
    let _ = app.update(key(KeyCode::Enter));
    assert_eq!(app.screen(), Screen::Marking, "{}", app.status().message);
    let geom = app.geometry().expect("fits");
    let mut want = Vec::new();
    // The corners: after the 32 steps forward (x 94, y 30, h 0), and after the left turn.
    for s in [drawn.states[32], drawn.states[94]] {
        let (cx, cy) = p.center(p.pose_of(s).unwrap());
        let (x, y, _) = geom.screen_of_pixel(cx, cy).expect("on screen");
        let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
        let pointed = app.marking().cursor;
        let _ = app.update(ch(' '));
        let star = *app.marking().marks.last().expect("a star");
        assert!(
            drawn.states.contains(&star),
            "star {:?} is off the path ({})",
            poses_of(&w, &[star]),
            app.status().message
        );
        if pointed != star {
            assert_says(
                &app.status().message,
                &format!(
                    "moved to {}, the nearest pose of your path",
                    w.state_label(star)
                ),
            );
        }
        // Near the corner, with the pointed car's heading.
        let (sx, sy) = p.center(p.pose_of(star).unwrap());
        assert!((sx - cx).hypot(sy - cy) <= 10.0, "{}", app.status().message);
        assert_eq!(p.pose_of(star).unwrap().heading, 0);
        want.push(star);
    }
    assert_eq!(app.marking().marks, want);
    // A click far from the path (the lot's top right) marks nothing and says why.
    let (x, y, _) = geom.screen_of_pixel(230.0, 40.0).expect("on screen");
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    let _ = app.update(ch(' '));
    assert_eq!(app.marking().marks, want);
    assert_begins(&app.status().message, "No star at");
    assert_says(&app.status().message, "px away");
    // Space on a star removes it.
    let (cx, cy) = p.center(p.pose_of(want[1]).unwrap());
    let (x, y, _) = geom.screen_of_pixel(cx, cy).expect("on screen");
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    let _ = app.update(ch(' '));
    assert_eq!(app.marking().marks, &want[..1], "{}", app.status().message);
}

/// The marked stars as poses of the lot.
fn poses_of(world: &World, states: &[StateId]) -> Vec<hiirl::world::Pose> {
    let Geometry::Parking(p) = &world.layout else {
        panic!("parking expected")
    };
    states
        .iter()
        .map(|&s| p.pose_of(s).expect("a pose"))
        .collect()
}

/// Item 3: the request says how the agent struggled, from the protocol's judgement: stuck (it
/// did not reach the star) or reached too dearly (a terrain map's cost budget).
#[test]
fn requests_tell_stuck_from_too_dear() {
    use hiirl::teach::protocol::Struggle;
    // grid12, an agent that never moves: stuck.
    let w = world("grid12");
    let mut app = app_on("grid12", Method::HiIrl, 120, 45);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let _ = app.update(key(KeyCode::Enter));
    let _ = app.update(trained(&w, 0, stuck_plan(&w)));
    let Screen::Drawing { request: Some(r) } = app.screen() else {
        panic!("a request expected")
    };
    assert!(!Target::from(r.to).reached(&w.mdp, r.attempt.last()));
    assert_eq!(
        r.struggle(&w),
        Struggle::Stuck {
            at: r.attempt.last(),
            steps: r.attempt.len()
        }
    );
    assert!(app
        .request_text(&r)
        .starts_with("The agent got stuck going from"));
    let t = draw(&app, 120, 45);
    let all = screen_text(&t);
    assert_says(&all, "It got stuck at");

    // terrain16, an agent that takes the fewest steps whatever they cost: it reaches stars
    // and the goal too dearly.
    let w = world("terrain16");
    let mut app = app_on("terrain16", Method::HiIrl, 140, 45);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let _ = app.update(key(KeyCode::Enter));
    let _ = app.update(trained(&w, 0, expert_plan(&w)));
    let mut dear = 0;
    while let Screen::Drawing { request: Some(r) } = app.screen() {
        let reached = Target::from(r.to).reached(&w.mdp, r.attempt.last());
        match r.struggle(&w) {
            Struggle::TooCostly { cost, best } => {
                assert!(reached);
                assert!(cost > best, "{cost} {best}");
                dear += 1;
                let text = app.request_text(&r);
                assert_says(&text, " at cost ");
                assert_says(&text, ", best ");
                assert_not_says(&text, "stuck");
                let t = draw(&app, 140, 45);
                let all = screen_text(&t);
                assert_says(&all, "It reached");
                assert_not_says(&all, "It got stuck");
            }
            Struggle::Stuck { at, .. } => {
                assert!(!reached);
                assert_eq!(at, r.attempt.last());
            }
            Struggle::Unsure { .. } => panic!("the default asks only where it struggles"),
        }
        let _ = app.update(ch('e'));
    }
    assert!(dear > 0, "no attempt reached its target too dearly");
}

/// Stars stand out over the paths: on a grid the star's whole cell is in the star colour; on
/// the lot the car's outline at the star's pose is drawn in a bright colour of its own.
#[test]
fn stars_are_drawn_over_the_paths() {
    let (star_cell, lot_star) = (Theme::dark().star_cell, Theme::dark().lot.star);
    let w = world("grid12");
    let mut app = app_on("grid12", Method::HiIrl, 100, 30);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let star = w.task.subgoals[0];
    let t = draw(&app, 100, 30);
    let Geometry::Grid(g) = &w.layout else {
        panic!("grid")
    };
    let (r, c) = g.cell_of(star);
    let rect = app.geometry().unwrap().cell_rect(r as usize, c as usize);
    for x in rect.left()..rect.right() {
        assert_eq!(t.backend().buffer()[(x, rect.y)].bg, star_cell);
    }

    let w = world("parking");
    let Geometry::Parking(p) = &w.layout else {
        panic!("parking")
    };
    let mut app = app_on("parking", Method::HiIrl, 140, 45);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    assert_eq!(app.screen(), Screen::Marking);
    // Drive the cursor car away so that it covers no star.
    for _ in 0..40 {
        let _ = app.update(key(KeyCode::Down));
    }
    let t = draw(&app, 140, 45);
    let geom = app.geometry().unwrap();
    let buf = t.backend().buffer();
    for pose in poses_of(&w, &w.task.subgoals) {
        let (dx, dy) = p.extent(pose.heading);
        let (x0, y0, x1, y1) = (pose.x, pose.y, pose.x + dx - 1, pose.y + dy - 1);
        let mut lit = 0;
        for (px, py) in [(x0, y0), (x1, y0), (x0, y1), (x1, y1), ((x0 + x1) / 2, y0)] {
            let (x, y, top) = geom.screen_of_pixel(px as f32, py as f32).expect("on");
            let cell = &buf[(x, y)];
            if (if top { cell.fg } else { cell.bg }) == lot_star {
                lit += 1;
            }
        }
        assert!(
            lit >= 4,
            "the outline of the star at {pose:?} is not drawn ({lit} of 5)"
        );
    }
}

/// Without a reason to teach on (the test at the oracle), `m` does nothing but say why.
#[test]
fn teach_more_is_not_offered_at_the_oracle() {
    let w = world("grid12");
    let mut app = app_on("grid12", Method::HiIrl, 120, 45);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let _ = app.update(key(KeyCode::Enter));
    let _ = app.update(trained(&w, 0, expert_plan(&w)));
    assert!(app.finish_offered());
    assert!(app.more_offered().is_none());
    assert_says(&app.status().message, "Nothing to ask");
    let _ = app.update(ch('m'));
    assert_eq!(app.screen(), Screen::Training);
    assert_says(&app.status().message, "within it");
}

/// Item 2: a round that asks for nothing while the test is far above the oracle says so (not
/// "Nothing to ask"), and `m` lets the person pick a start (a test start is refused) and draw
/// from it; the demonstration joins D unasked, and the next round trains on it.
#[test]
fn teach_more_when_the_agent_stops_asking_too_early() {
    let w = world("grid12");
    let lazy = lazy_at_tests_plan(&w);
    let mut app = app_on("grid12", Method::HiIrl, 120, 45);
    let _ = app.update(ch('e'));
    let _ = app.update(ch('e'));
    let _ = app.update(key(KeyCode::Enter));
    assert_eq!(app.screen(), Screen::Training);
    let _ = app.update(trained(&w, 0, lazy.clone()));
    assert!(app.finish_offered(), "{}", app.status().message);
    let msg = app.status().message.clone();
    assert_says(&msg, "The agent asks for nothing more, but its test steps");
    assert_says(&msg, "above the oracle's");
    assert_says(&msg, "m teaches it from a start you pick");
    assert_not_says(&msg, "Nothing to ask");
    let t = draw(&app, 120, 45);
    let side = app.geometry().expect("fits").panes.side;
    let buf = t.backend().buffer();
    let text: String = (side.top()..side.bottom())
        .flat_map(|y| (side.left()..side.right()).map(move |x| (x, y)))
        .map(|(x, y)| buf[(x, y)].symbol().to_string())
        .collect();
    assert_says(&text, "asks for nothing more");

    // m while the next round runs: that round reports first, then picking starts.
    let cmds = app.update(key(KeyCode::Tab));
    assert!(
        cmds.iter().any(|c| matches!(c, Effect::Train(_))),
        "{cmds:?}"
    );
    let _ = app.update(ch('m'));
    assert_eq!(app.screen(), Screen::Training);
    let _ = app.update(trained(&w, 1, lazy.clone()));
    assert_eq!(app.screen(), Screen::PickStart, "{}", app.status().message);
    assert!(
        app.update(key(KeyCode::Tab)).is_empty(),
        "no round starts while picking"
    );

    // A test start is refused; a free cell that is not one is taken.
    let (x, y) = cell_xy(&app, w.task.test_starts[0]);
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    let _ = app.update(key(KeyCode::Enter));
    assert_eq!(app.screen(), Screen::PickStart);
    assert_begins(&app.status().message, "Refused");
    assert_says(&app.status().message, "test start");
    let from = state_at(&w, 7, 1);
    let (x, y) = cell_xy(&app, from);
    let _ = app.update(mouse(MouseEventKind::Down(MouseButton::Left), x, y));
    let _ = app.update(mouse(MouseEventKind::Up(MouseButton::Left), x, y));
    let _ = app.update(key(KeyCode::Enter));
    assert_eq!(app.screen(), Screen::Drawing { request: None });
    assert_eq!(app.draft().map(|d| d.traj.first()), Some(from));
    key_in_expert_path(&mut app, &w.mdp.goals);
    let drawn = app.draft().expect("drawing").traj.clone();
    let cmds = app.update(key(KeyCode::Enter));
    assert_says(&app.status().message, "given unasked");
    let p = app.protocol();
    let last = p.demos().last().expect("a demonstration");
    assert_eq!(last.traj, drawn);
    assert_eq!(last.giver, Giver::Person);
    assert_eq!(last.extra_after, Some(2));
    assert!(last.request.is_none());
    // The tries were seen already: the next round starts at once, on the new demonstration.
    assert_eq!(app.screen(), Screen::Training);
    let Some(Effect::Train(job)) = cmds.iter().find(|c| matches!(c, Effect::Train(_))) else {
        panic!("the next round should train, got {cmds:?}");
    };
    assert!(job.demos.contains(&drawn));
    assert!(!job.steady);
}

/// A round with nothing new to learn from (the default protocol keeps the reward as it was)
/// says so, where it said "trained (0 iterations)"; a round with a new demonstration still says
/// how many iterations it ran.
#[test]
fn a_steady_round_says_it_kept_the_reward() {
    let w = world("grid12");
    let cfg = hiirl::teach::ProtocolConfig::for_world(&w);
    assert!(
        cfg.protocol.steady_rounds(),
        "the default protocol keeps steady rounds"
    );
    let mut app = App::with_config(Arc::clone(&w), Method::HiIrl, cfg, 1, false);
    let _ = app.update(Event::Resize(120, 45));
    for e in [ch('e'), ch('e'), key(KeyCode::Enter)] {
        let _ = app.update(e);
    }
    let _ = app.update(trained(&w, 0, expert_plan(&w)));
    let first = app.status().message.clone();
    assert_begins(&first, "Round 0 trained (60 iterations)");
    // Tab: the person has seen the tries, and the next round starts.
    let _ = app.update(key(KeyCode::Tab));
    assert_eq!(app.protocol().need(), Need::Train, "{first}");
    assert!(
        app.protocol().steady_round(),
        "nothing new after an expert round"
    );
    let _ = app.update(trained(&w, 1, expert_plan(&w)));
    let msg = &app.status().message;
    assert_begins(
        msg,
        "Round 1 kept the reward (nothing new to learn from): the test tasks take",
    );
    assert_not_says(msg, "iterations");
}

/// A round whose new reward failed a start the one before passed says so and that it keeps the
/// reward of the round before (the training thread sends the kept plan and those starts), and
/// the curve point records the starts.
#[test]
fn a_round_that_keeps_the_reward_before_says_so() {
    let w = world("grid12");
    let cfg = hiirl::teach::ProtocolConfig::for_world(&w);
    let mut app = App::with_config(Arc::clone(&w), Method::HiIrl, cfg, 1, false);
    let _ = app.update(Event::Resize(120, 45));
    for e in [ch('e'), ch('e'), key(KeyCode::Enter)] {
        let _ = app.update(e);
    }
    let Event::Worker(WorkerMsg::Trained {
        round,
        iters_run,
        reward,
        plan,
        ..
    }) = trained(&w, 0, expert_plan(&w))
    else {
        panic!("a trained message")
    };
    let _ = app.update(Event::Worker(WorkerMsg::Trained {
        round,
        iters_run,
        reward,
        plan,
        kept: vec![w.mdp.start],
    }));
    let msg = &app.status().message;
    let from = format!(
        "but the new reward failed from {}",
        w.state_label(w.mdp.start)
    );
    assert_says(msg, &from);
    assert_says(msg, "it keeps the reward of the round before");
    let last = app.protocol().curve().last().expect("a curve point");
    assert_eq!(last.kept, vec![w.mdp.start]);
}
