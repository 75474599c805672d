//! The map editor (`hiirl edit`) without a terminal: scripted sessions through `Editor::update`,
//! saves through `editor::perform` loaded back with the real loader, and its screen on
//! ratatui's TestBackend.

use crate::support::tui::{ch, ctrl, key, mouse};
use hiirl::tui::editor::doc::{DocWorld, PlaceList};
use hiirl::tui::editor::keys::KEYS;
use hiirl::tui::editor::model::{NO_CLASS_BRUSH, PARKING_READ_ONLY};
use hiirl::tui::editor::{perform, Check, EditEffect, EditOutcome, Editor, Mode};
use hiirl::tui::event::Event;
use hiirl::tui::kit::viewport::Picture;
use hiirl::world::map_file::{load_world, Place};
use hiirl::world::{Geometry, StateId, World};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, MouseButton, MouseEventKind};
use ratatui::layout::Rect;
use ratatui::Terminal;
use std::path::Path;

/// Send `events`, carrying out what the editor asks (the saves), as the terminal loop does.
fn send(ed: &mut Editor, events: impl IntoIterator<Item = Event>) {
    for ev in events {
        let fx = ed.update(ev);
        perform(ed, fx);
    }
}

/// `n` presses of `code`.
fn times(code: KeyCode, n: usize) -> Vec<Event> {
    vec![key(code); n]
}

/// The terminal cell at the middle of grid cell `(r, c)` on the editor's current screen.
fn screen_of(ed: &Editor, r: usize, c: usize) -> (u16, u16) {
    let (w, h) = ed.size();
    let geom = ed.geometry_in(Rect::new(0, 0, w, h)).expect("the map fits");
    let Picture::Grid { cw, ch, .. } = geom.view.picture else {
        panic!("not a grid");
    };
    let (x, y) = geom.view.screen_of_cell(r, c).expect("the cell is in view");
    (x + cw / 2, y + ch / 2)
}

fn draw(ed: &Editor, w: u16, h: u16) -> Terminal<TestBackend> {
    let mut t = Terminal::new(TestBackend::new(w, h)).expect("test backend");
    t.draw(|f| f.render_widget(ed, f.area())).expect("draw");
    t
}

fn state(world: &World, r: usize, c: usize) -> StateId {
    let Geometry::Grid(g) = &world.layout else {
        panic!("not a grid");
    };
    g.state_at_cell(r, c)
        .unwrap_or_else(|| panic!("({r}, {c}) is not a free cell"))
}

/// A new 6x5 map drawn and placed by keys and the mouse, saved, and loaded back.
#[test]
fn scripted_session_draws_places_saves_and_loads() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("new.ron");
    let mut ed = Editor::open(&path, (6, 5)).expect("a new map");
    assert!(ed.dirty(), "a new map is unsaved");
    send(&mut ed, [Event::Resize(120, 45), ch('1')]);
    assert_eq!(ed.brush_label(), "wall #");
    // A wall down column 2 from row 0 to row 3, dragged with the mouse: the gap is (4, 2).
    let (x0, y0) = screen_of(&ed, 0, 2);
    let (x1, y1) = screen_of(&ed, 3, 2);
    send(
        &mut ed,
        [
            mouse(MouseEventKind::Down(MouseButton::Left), x0, y0),
            mouse(MouseEventKind::Drag(MouseButton::Left), x1, y1),
            mouse(MouseEventKind::Up(MouseButton::Left), x1, y1),
        ],
    );
    let walls = (0..4).filter(|&r| ed.doc().cell(r, 2) == Some('#')).count();
    assert_eq!(walls, 4, "the drag painted every cell between its ends");
    // One more wall by the keys, then painted free again with brush 2.
    send(&mut ed, [ch('j'), ch('l'), key(KeyCode::Char(' '))]);
    assert_eq!(ed.cursor(), (4, 3));
    assert_eq!(ed.doc().cell(4, 3), Some('#'));
    send(&mut ed, [ch('2'), key(KeyCode::Char(' '))]);
    assert_eq!(ed.doc().cell(4, 3), Some('.'));
    // The start moves to (1, 0); the goal to (4, 5) is where it was made. A star in the gap,
    // a test start at (0, 4), a training start at (1, 1).
    send(&mut ed, [ch('h'), ch('h'), ch('h')]);
    send(&mut ed, times(KeyCode::Up, 3));
    assert_eq!(ed.cursor(), (1, 0));
    send(&mut ed, [ch('S')]);
    send(&mut ed, times(KeyCode::Down, 3));
    send(&mut ed, times(KeyCode::Right, 2));
    send(&mut ed, [ch('*')]);
    send(&mut ed, times(KeyCode::Up, 4));
    send(&mut ed, times(KeyCode::Right, 2));
    send(&mut ed, [ch('T')]);
    send(&mut ed, times(KeyCode::Left, 3));
    send(&mut ed, [ch('j'), ch('D')]);
    assert_eq!(ed.doc().cell(0, 0), Some('.'), "the old start is free");
    let free = 6 * 5 - walls;
    assert!(
        matches!(ed.check(), Check::Loads { states, .. } if *states == free),
        "{:?}",
        ed.check()
    );
    assert!(!path.exists(), "nothing is written before Ctrl-S");
    send(&mut ed, [ctrl('s')]);
    assert!(!ed.dirty());
    assert!(ed.message().starts_with("Saved "), "{}", ed.message());
    let world = load_world(&path).unwrap_or_else(|e| panic!("the saved map does not load: {e}"));
    assert_eq!(world.mdp.n_states, free);
    assert_eq!(world.name, "new");
    assert_eq!(world.mdp.start, state(&world, 1, 0));
    assert_eq!(world.mdp.goals, vec![state(&world, 4, 5)]);
    assert_eq!(world.task.subgoals, vec![state(&world, 4, 2)]);
    assert_eq!(world.task.test_starts, vec![state(&world, 0, 4)]);
    assert_eq!(
        world.task.train_starts,
        vec![state(&world, 1, 0), state(&world, 1, 1)]
    );
    let text = std::fs::read_to_string(&path).expect("read back");
    assert!(
        text.starts_with("// Map new (hiirl map format version 1)."),
        "{text}"
    );
    assert!(text.contains("\"S.#...\", // 1"), "{text}");
    // The name, edited: kept (End), erased and typed; saved again and loaded.
    send(
        &mut ed,
        [ch('n'), key(KeyCode::End), key(KeyCode::Backspace)],
    );
    send(&mut ed, "ws".chars().map(ch));
    send(&mut ed, [key(KeyCode::Enter), ctrl('s')]);
    assert_eq!(load_world(&path).expect("loads").name, "news");
}

/// A map the loader refuses is never written: the message is the loader's, the file stays.
#[test]
fn an_invalid_map_cannot_be_saved() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("bad.ron");
    let mut ed = Editor::open(&path, (5, 4)).expect("a new map");
    send(&mut ed, [Event::Resize(100, 30), ctrl('s')]);
    assert_eq!(
        ed.message(),
        "Not saved: `test_starts` is empty; list at least one start for the test tasks"
    );
    assert!(!path.exists(), "a refused map must not create the file");
    // Valid once it has a test start at (0, 2); saved.
    send(&mut ed, [ch('l'), ch('l'), ch('T'), ctrl('s')]);
    let saved = std::fs::read(&path).expect("saved");
    // A training start on the test start: refused, and the check says why.
    send(&mut ed, [ch('D')]);
    let overlap =
        "train start (0, 2) is also a test start; test and training starts must be disjoint";
    assert_eq!(ed.check(), &Check::Refused(overlap.to_string()));
    send(&mut ed, [ctrl('s')]);
    assert_eq!(ed.message(), format!("Not saved: {overlap}"));
    send(&mut ed, [ch('D')]);
    // Walls around the goal at (3, 4): unreachable.
    send(
        &mut ed,
        [ch('1'), ch('j'), ch('j'), ch('l'), ch('l'), ch(' ')],
    );
    send(&mut ed, [ch('j'), ch('h'), ch(' ')]);
    assert_eq!(ed.cursor(), (3, 3));
    send(&mut ed, [ctrl('s')]);
    assert_eq!(
        ed.message(),
        "Not saved: the goal is not reachable from the start (0, 0)"
    );
    assert_eq!(
        std::fs::read(&path).expect("still there"),
        saved,
        "the file changed"
    );
    // Nor can it be taught on.
    send(&mut ed, [ch('t')]);
    assert!(ed.outcome().is_none());
    assert!(ed
        .message()
        .starts_with("Cannot teach on this map: the goal is not reachable"));
}

/// Compare two worlds as the teaching engine sees them.
fn assert_same_world(a: &World, b: &World, what: &str) {
    assert_eq!(a.name, b.name, "{what}");
    assert_eq!(a.description, b.description, "{what}");
    assert_eq!(a.mdp.n_states, b.mdp.n_states, "{what}");
    assert_eq!(a.mdp.next, b.mdp.next, "{what}");
    assert_eq!(a.mdp.start, b.mdp.start, "{what}");
    assert_eq!(a.mdp.goals, b.mdp.goals, "{what}");
    assert_eq!(a.mdp.cost, b.mdp.cost, "{what}");
    assert_eq!(a.task.subgoals, b.task.subgoals, "{what}");
    assert_eq!(a.task.test_starts, b.task.test_starts, "{what}");
    assert_eq!(a.task.train_starts, b.task.train_starts, "{what}");
    assert_eq!(a.settings, b.settings, "{what}");
    match (&a.layout, &b.layout) {
        (Geometry::Grid(x), Geometry::Grid(y)) => {
            assert_eq!(
                (x.rows, x.cols, &x.walls),
                (y.rows, y.cols, &y.walls),
                "{what}"
            );
            assert_eq!(x.terrain, y.terrain, "{what}");
        }
        (Geometry::Parking(x), Geometry::Parking(y)) => {
            assert_eq!(x.raster, y.raster, "{what}");
            assert_eq!(x.poses, y.poses, "{what}");
        }
        _ => panic!("{what}: the world changed kind"),
    }
}

/// Every bundled map, opened and saved without a change, loads to the same world.
#[test]
fn bundled_maps_saved_unchanged_load_to_the_same_world() {
    let dir = tempfile::tempdir().expect("temp dir");
    for name in crate::support::BUNDLED {
        let original = format!("maps/{name}.ron");
        let copy = dir.path().join(format!("{name}.ron"));
        std::fs::copy(&original, &copy).expect("copy");
        let mut ed = Editor::open(&copy, (16, 16)).expect("opens");
        assert!(!ed.dirty(), "{name}: opened maps start clean");
        assert!(
            matches!(ed.check(), Check::Loads { .. }),
            "{name}: {:?}",
            ed.check()
        );
        send(&mut ed, [ctrl('s')]);
        assert!(
            ed.message().starts_with("Saved"),
            "{name}: {}",
            ed.message()
        );
        let before = load_world(Path::new(&original)).expect("bundled loads");
        let after = load_world(&copy).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_same_world(&before, &after, name);
        // The header comments are kept.
        let head = std::fs::read_to_string(&original).expect("read");
        let saved = std::fs::read_to_string(&copy).expect("read");
        assert_eq!(head.lines().next(), saved.lines().next(), "{name}");
    }
}

/// The editor's screen on terrain16 at 120x45: scaled cells, terrain colours in the side panel.
#[test]
fn editor_screen_snapshot() {
    let mut ed = Editor::open(Path::new("maps/terrain16.ron"), (16, 16)).expect("opens");
    send(
        &mut ed,
        [Event::Resize(120, 45), ch('3'), ch('j'), ch('l'), ch('l')],
    );
    let t = draw(&ed, 120, 45);
    insta::assert_snapshot!("editor_terrain16", t.backend());
}

/// The parking lot's raster is read-only; stars and starts are placed at the cursor car.
#[test]
fn parking_is_read_only_but_for_its_places() {
    let dir = tempfile::tempdir().expect("temp dir");
    let copy = dir.path().join("parking.ron");
    std::fs::copy("maps/parking.ron", &copy).expect("copy");
    let mut ed = Editor::open(&copy, (16, 16)).expect("opens");
    let raster = |ed: &Editor| match &ed.doc().world {
        DocWorld::Parking(spec) => spec.raster.clone(),
        DocWorld::Grid { .. } => panic!("not parking"),
    };
    let before = raster(&ed);
    send(&mut ed, [Event::Resize(120, 45), ch('1'), ch(' '), ch('S')]);
    assert_eq!(ed.message(), PARKING_READ_ONLY);
    assert_eq!(raster(&ed), before);
    assert!(!ed.dirty());
    // The cursor car starts at the map's start; two steps right gives a free pose.
    let start = ed.cursor_pose();
    send(&mut ed, [ch('l'), ch('l'), ch('*')]);
    let pose = ed.cursor_pose();
    assert_eq!(pose.x, start.x + 4, "the map's step is 2 pixels");
    assert!(ed
        .doc()
        .list(PlaceList::Subgoals)
        .contains(&Place::Pose(pose)));
    assert!(ed.dirty());
    send(&mut ed, [ctrl('s')]);
    let world = load_world(&copy).unwrap_or_else(|e| panic!("{e}"));
    let Geometry::Parking(p) = &world.layout else {
        panic!("not parking");
    };
    assert_eq!(world.task.subgoals.last().copied(), p.state_of(pose));
    // A click on the lot moves the cursor car; nothing panics on the lot's edges.
    send(
        &mut ed,
        [mouse(MouseEventKind::Down(MouseButton::Left), 5, 5)],
    );
    send(&mut ed, times(KeyCode::Left, 300));
    send(&mut ed, times(KeyCode::Up, 300));
    assert_eq!((ed.cursor_pose().x, ed.cursor_pose().y), (0, 0));
    send(&mut ed, [ch(']')]);
    assert_eq!(ed.cursor_pose().heading, 1);
}

/// `q` with unsaved changes asks; Esc carries on, `n` quits without writing.
#[test]
fn quit_with_unsaved_changes_asks() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("q.ron");
    let mut ed = Editor::open(&path, (4, 4)).expect("new");
    send(&mut ed, [Event::Resize(100, 30), ch('q')]);
    assert_eq!(ed.mode(), &Mode::ConfirmQuit);
    let t = draw(&ed, 100, 30);
    let screen = format!("{:?}", t.backend());
    assert!(screen.contains("The map has unsaved changes. Save them?"));
    send(&mut ed, [key(KeyCode::Esc)]);
    assert_eq!(ed.mode(), &Mode::Normal);
    // y on a map that does not load (no test start): not saved, still editing.
    send(&mut ed, [ch('q'), ch('y')]);
    assert!(ed.outcome().is_none());
    assert_eq!(
        ed.message(),
        "Not saved: `test_starts` is empty; list at least one start for the test tasks (q, then n, quits without saving)"
    );
    send(&mut ed, [ch('q'), ch('n')]);
    assert_eq!(ed.outcome(), Some(&EditOutcome::Quit));
    assert!(!path.exists());
    // A clean map quits at once.
    let mut clean = Editor::open(Path::new("maps/grid12.ron"), (4, 4)).expect("opens");
    send(&mut clean, [ch('q')]);
    assert_eq!(clean.outcome(), Some(&EditOutcome::Quit));
}

/// `t` saves a changed map first, then ends the editor asking for teach on it.
#[test]
fn teach_saves_first() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("t.ron");
    let mut ed = Editor::open(&path, (4, 3)).expect("new");
    send(&mut ed, [ch('l'), ch('T'), ch('t')]);
    assert_eq!(ed.outcome(), Some(&EditOutcome::Teach(path.clone())));
    assert_eq!(
        load_world(&path).expect("saved before teach").mdp.n_states,
        12
    );
}

/// A signal ends the editor; unsaved work goes to the recovery file, the map file is untouched.
#[test]
fn a_signal_keeps_unsaved_work_beside_the_map() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("s.ron");
    let mut ed = Editor::open(&path, (4, 3)).expect("new");
    send(&mut ed, [ch('1'), ch('l'), ch(' '), Event::Signal(15)]);
    assert_eq!(ed.outcome(), Some(&EditOutcome::Signal(15)));
    assert!(!path.exists());
    let kept = std::fs::read_to_string(ed.recovery_path()).expect("recovery file");
    assert!(kept.contains("\"S#..\", // 0"), "{kept}");
    assert!(ed
        .recovered()
        .is_some_and(|n| n.starts_with("unsaved changes kept in")));
    // After the end, input changes nothing.
    send(&mut ed, [ch('l'), ch(' ')]);
    assert_eq!(ed.doc().cell(0, 2), Some('.'));
}

/// The help overlay shows every binding of the key table.
#[test]
fn help_lists_the_key_table() {
    let mut ed = Editor::open(Path::new("maps/grid12.ron"), (4, 4)).expect("opens");
    send(&mut ed, [Event::Resize(120, 45), ch('?')]);
    assert_eq!(ed.mode(), &Mode::Help);
    let t = draw(&ed, 120, 45);
    let screen = format!("{:?}", t.backend());
    for b in KEYS {
        for line in b.help {
            assert!(screen.contains(line), "help lacks {line:?}");
        }
        assert!(screen.contains(b.label), "help lacks {:?}", b.label);
    }
    send(&mut ed, [key(KeyCode::Esc)]);
    assert_eq!(ed.mode(), &Mode::Normal);
}

/// Random keys, clicks, drags and resizes (tiny terminals included), drawn after each: no panic,
/// and the check always agrees with the loader on the text a save would write.
#[test]
fn no_input_panics() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let dir = tempfile::tempdir().expect("temp dir");
    let keys: Vec<KeyCode> = [
        KeyCode::Up,
        KeyCode::Down,
        KeyCode::Left,
        KeyCode::Right,
        KeyCode::Enter,
        KeyCode::Esc,
        KeyCode::Backspace,
        KeyCode::Tab,
    ]
    .into_iter()
    .chain("hjkl 123456789#.SG*TD[]n?xm=r".chars().map(KeyCode::Char))
    .collect();
    for name in ["grid12", "terrain16", "parking"] {
        let copy = dir.path().join(format!("{name}.ron"));
        std::fs::copy(format!("maps/{name}.ron"), &copy).expect("copy");
        let mut ed = Editor::open(&copy, (16, 16)).expect("opens");
        let mut size = (120u16, 45u16);
        for i in 0..400 {
            let ev = match rng.random_range(0..10) {
                0 => {
                    size = (rng.random_range(0..160), rng.random_range(0..60));
                    Event::Resize(size.0, size.1)
                }
                1..=3 => {
                    let kind = [
                        MouseEventKind::Down(MouseButton::Left),
                        MouseEventKind::Drag(MouseButton::Left),
                        MouseEventKind::Up(MouseButton::Left),
                    ][rng.random_range(0..3)];
                    mouse(
                        kind,
                        rng.random_range(0..size.0.max(1) + 5),
                        rng.random_range(0..size.1.max(1) + 5),
                    )
                }
                _ => key(keys[rng.random_range(0..keys.len())]),
            };
            // Never the quit or save keys: the session must go on (and write nothing).
            let _ = ed.update(ev);
            if i % 8 == 0 {
                let _ = draw(&ed, size.0.max(1), size.1.max(1));
            }
        }
        let text = ed.doc().to_ron();
        let loads = hiirl::world::map_file::parse_world(&text, "x").is_ok();
        assert_eq!(matches!(ed.check(), Check::Loads { .. }), loads, "{name}");
    }
    for (w, h) in [(1, 1), (10, 5), (40, 12), (60, 20)] {
        let ed = Editor::open(Path::new("maps/grid32.ron"), (16, 16)).expect("opens");
        let t = draw(&ed, w, h);
        let screen = format!("{:?}", t.backend());
        // 40x12 cannot hold a window of 8x8 cells beside the panel; 60x20 shows a window.
        if w == 40 {
            assert!(screen.contains("Terminal too small"), "{w}x{h}");
        }
        if w == 60 {
            assert!(screen.contains("grid32 · rows 0-"), "{w}x{h}: {screen}");
        }
    }
}

/// Saving fails on a folder that does not exist: the message says so and the editor stays.
#[test]
fn a_failed_write_is_reported() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("missing").join("m.ron");
    let mut ed = Editor::open(&path, (4, 3)).expect("new");
    send(&mut ed, [ch('l'), ch('T'), ctrl('s')]);
    assert!(
        ed.message().starts_with("Saving failed:"),
        "{}",
        ed.message()
    );
    assert!(ed.dirty());
    let fx = ed.update(ctrl('s'));
    assert!(matches!(fx.as_slice(), [EditEffect::Save(_)]));
}

/// `u` undoes one change at a time, a whole drag stroke at once, back to the map as opened.
#[test]
fn undo_steps_back_through_changes_and_strokes() {
    let mut ed = Editor::open(Path::new("maps/grid12.ron"), (16, 16)).expect("opens");
    let opened = ed.doc().clone();
    send(&mut ed, [Event::Resize(120, 45)]);
    let (x0, y0) = screen_of(&ed, 1, 1);
    let (x1, y1) = screen_of(&ed, 1, 4);
    send(
        &mut ed,
        [
            mouse(MouseEventKind::Down(MouseButton::Left), x0, y0),
            mouse(MouseEventKind::Drag(MouseButton::Left), x1, y0),
            mouse(MouseEventKind::Drag(MouseButton::Left), x1, y1 + 1),
            mouse(MouseEventKind::Up(MouseButton::Left), x1, y1 + 1),
        ],
    );
    let stroke = ed.doc().clone();
    assert_ne!(stroke, opened, "the stroke painted walls");
    assert_eq!(ed.doc().cell(1, 2), Some('#'));
    send(&mut ed, [ch('*')]);
    assert_ne!(ed.doc(), &stroke);
    send(&mut ed, [ch('u')]);
    assert_eq!(ed.doc(), &stroke, "the star is undone");
    send(&mut ed, [ch('u')]);
    assert_eq!(ed.doc(), &opened, "the whole stroke is undone at once");
    assert_eq!(
        ed.check(),
        &Editor::open(Path::new("maps/grid12.ron"), (16, 16))
            .expect("opens")
            .check()
            .clone()
    );
    send(&mut ed, [ch('u')]);
    assert_eq!(ed.message(), "Nothing to undo.");
}

/// `hiirl edit` on a file that is no map, or with a size out of range, stops before the
/// terminal is touched: the loader's or the flag's message, exit code 2.
#[test]
fn edit_refuses_a_file_that_is_no_map_and_a_size_out_of_range() {
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_hiirl"))
            .arg("edit")
            .args(args)
            .stdin(std::process::Stdio::null())
            .output()
            .expect("run hiirl")
    };
    let out = run(&["Cargo.toml"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("Cargo.toml:1:1: cannot parse the map"),
        "{err}"
    );
    let out = run(&["new.ron", "--size", "1x300"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("Size 1x300 is out of range: each side must be from 2 to 256"),
        "{err}"
    );
    assert!(!Path::new("new.ron").exists());
}

/// A map the loader refuses but that parses opens, to be fixed: the check is the loader's own
/// sentence for the same file.
#[test]
fn a_refused_map_opens_with_the_loaders_sentence() {
    for name in [
        "goal_unreachable_from_start",
        "duplicate_place",
        "goal_as_test_start",
    ] {
        let path = format!("tests/bad_maps/{name}.ron");
        let ed = Editor::open(Path::new(&path), (16, 16)).unwrap_or_else(|e| panic!("{e}"));
        let err = load_world(Path::new(&path)).expect_err("a bad map");
        assert_eq!(
            ed.check(),
            &Check::Refused(hiirl::tui::editor::model::sentence(
                &err,
                ed.doc().terrain()
            )),
            "{name}"
        );
    }
}

/// A grid larger than the terminal shows a window that follows the cursor; clicks land on the
/// cell drawn under the mouse, wherever the window is.
#[test]
fn a_grid_larger_than_the_terminal_scrolls_with_the_cursor() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut ed = Editor::open(&dir.path().join("big.ron"), (100, 80)).expect("new");
    send(&mut ed, [Event::Resize(120, 45)]);
    let geom = |ed: &Editor| ed.geometry_in(Rect::new(0, 0, 120, 45)).expect("fits");
    let Picture::Grid {
        vis_rows, vis_cols, ..
    } = geom(&ed).view.picture
    else {
        panic!("not a grid");
    };
    assert!(vis_rows < 80 && vis_cols < 100, "{vis_rows}x{vis_cols}");
    assert_eq!(ed.offset(), (0, 0));
    send(&mut ed, times(KeyCode::Down, 79));
    send(&mut ed, times(KeyCode::Right, 99));
    assert_eq!(ed.cursor(), (79, 99));
    assert_eq!(ed.offset(), (80 - vis_rows, 100 - vis_cols));
    // The goal is drawn in the bottom-right corner of the window.
    let (x, y) = geom(&ed).view.screen_of_cell(79, 99).expect("in view");
    let t = draw(&ed, 120, 45);
    assert_eq!(t.backend().buffer()[(x, y)].symbol(), "G");
    // A click two cells up and left paints there.
    send(&mut ed, [ch('1')]);
    let (x, y) = screen_of(&ed, 77, 97);
    send(
        &mut ed,
        [mouse(MouseEventKind::Down(MouseButton::Left), x, y)],
    );
    assert_eq!(ed.doc().cell(77, 97), Some('#'));
    assert_eq!(
        ed.offset(),
        (80 - vis_rows, 100 - vis_cols),
        "a click in view does not scroll"
    );
    // Back to the top-left corner: the window follows.
    send(&mut ed, times(KeyCode::Up, 79));
    send(&mut ed, times(KeyCode::Left, 99));
    assert_eq!(ed.offset(), (0, 0));
}

/// Type `text` into the open prompt and press Enter.
fn answer(ed: &mut Editor, text: &str) {
    send(ed, text.chars().map(ch));
    send(ed, [key(KeyCode::Enter)]);
}

/// The open prompt's text and refusal, or a panic naming the mode.
fn prompt(ed: &Editor) -> (String, Option<String>) {
    match ed.mode() {
        Mode::Prompt(p) => (p.text.clone(), p.error.clone()),
        other => panic!("no prompt is open: {other:?}"),
    }
}

/// The entry cost of grid cell `(r, c)` in a loaded world.
fn cost_at(world: &World, r: usize, c: usize) -> f64 {
    let Geometry::Grid(g) = &world.layout else {
        panic!("not a grid");
    };
    g.terrain_of(state(world, r, c)).map_or(1.0, |t| t.cost)
}

/// `+` on a new map adds terrain classes as typed (a default name when none is given); each is
/// the brush at once, and a save loads with the real loader to the costs typed.
#[test]
fn a_class_added_and_painted_saves_with_the_cost_typed() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("river.ron");
    let mut ed = Editor::open(&path, (6, 5)).expect("a new map");
    send(&mut ed, [Event::Resize(120, 45), ch('+')]);
    assert_eq!(prompt(&ed), (String::new(), None));
    answer(&mut ed, "~ 20 river");
    assert_eq!(ed.mode(), &Mode::Normal, "{}", ed.message());
    assert_eq!(ed.brush_label(), "river ~");
    assert_eq!(ed.brush(), 2);
    // Down column 2, rows 0 to 3, with the new brush.
    send(&mut ed, [ch('l'), ch('l')]);
    for _ in 0..4 {
        send(&mut ed, [ch(' '), ch('j')]);
    }
    send(&mut ed, [ch('+')]);
    answer(&mut ed, "  w   2.5  ");
    assert_eq!(ed.brush_label(), "terrain w");
    send(&mut ed, [ch('l'), ch(' '), ch('T')]);
    assert_eq!(ed.doc().cell(4, 3), Some('w'));
    send(&mut ed, [ctrl('s')]);
    assert!(ed.message().starts_with("Saved "), "{}", ed.message());
    let world = load_world(&path).unwrap_or_else(|e| panic!("the saved map does not load: {e}"));
    for r in 0..4 {
        assert_eq!(cost_at(&world, r, 2), 20.0, "row {r}");
    }
    assert_eq!(cost_at(&world, 4, 3), 2.5);
    assert_eq!(cost_at(&world, 4, 2), 1.0, "painting stopped at row 3");
    let Geometry::Grid(g) = &world.layout else {
        panic!("not a grid");
    };
    let classes: Vec<(char, &str)> = g.terrains.iter().map(|t| (t.ch, t.name.as_str())).collect();
    assert_eq!(classes, vec![('~', "river"), ('w', "terrain w")]);
}

/// A class the loader would refuse is not added: the prompt stays with the text and the
/// loader's sentence; Esc cancels; parking maps are refused.
#[test]
fn a_class_the_loader_would_refuse_is_not_added() {
    let mut ed = Editor::open(Path::new("maps/terrain16.ron"), (16, 16)).expect("opens");
    let opened = ed.doc().clone();
    for (typed, says) in [
        ("m 3", "as terrain class `m` (mud) does"),
        ("# 3", "keeps for itself"),
        ("S 3", "keeps for itself"),
        (". 3", "keeps for itself"),
        ("~ 0", "out of range"),
        ("~ -2", "out of range"),
        ("~ 2e6", "out of range"),
        ("~ inf", "out of range"),
        ("~ 3 mud", "names must differ"),
        ("~ twenty", "is not a number"),
        ("~", "No cost"),
        ("ab 3", "is not one character"),
        ("", "Nothing typed"),
        ("é 3", "printable ASCII"),
    ] {
        send(&mut ed, [ch('+')]);
        answer(&mut ed, typed);
        let (text, error) = prompt(&ed);
        assert_eq!(text, typed, "the text stays");
        let error = error.unwrap_or_else(|| panic!("{typed:?} was accepted"));
        assert!(error.contains(says), "{typed:?}: {error}");
        assert_eq!(ed.doc(), &opened, "{typed:?} changed the map");
        send(&mut ed, [key(KeyCode::Esc)]);
        assert_eq!(ed.mode(), &Mode::Normal);
        assert_eq!(ed.message(), "No class added.");
    }
    assert!(!ed.dirty());
    let mut park = Editor::open(Path::new("maps/parking.ron"), (16, 16)).expect("opens");
    for k in ['+', 'c', '-', 'R'] {
        send(&mut park, [ch(k)]);
        assert_eq!(park.mode(), &Mode::Normal, "{k}");
        assert_eq!(park.message(), PARKING_READ_ONLY, "{k}");
    }
}

/// `c` changes the brush's class's cost (the loader's range holds), `-` removes a class no
/// cell uses and refuses one that cells use; `u` undoes each.
#[test]
fn a_class_cost_changes_and_an_unused_class_is_removed() {
    let mut ed = Editor::open(Path::new("maps/terrain16.ron"), (16, 16)).expect("opens");
    let opened = ed.doc().clone();
    send(&mut ed, [ch('c')]);
    assert_eq!(ed.message(), NO_CLASS_BRUSH, "brush 1 is no class");
    assert_eq!(ed.mode(), &Mode::Normal);
    send(&mut ed, [ch('3'), ch('c')]);
    assert_eq!(prompt(&ed).0, "4", "the prompt starts at mud's cost");
    send(&mut ed, [key(KeyCode::Backspace)]);
    answer(&mut ed, "0");
    assert!(prompt(&ed).1.is_some_and(|e| e.contains("out of range")));
    assert_eq!(ed.doc(), &opened);
    send(&mut ed, [key(KeyCode::Backspace)]);
    answer(&mut ed, "7.5");
    assert_eq!(ed.mode(), &Mode::Normal);
    assert_eq!(ed.doc().terrain()[0].cost, Some(7.5));
    assert!(
        matches!(ed.check(), Check::Loads { .. }),
        "{:?}",
        ed.check()
    );
    let costly = ed.doc().clone();
    // Mud is painted on cells: not removed.
    send(&mut ed, [ch('-')]);
    assert!(
        ed.message()
            .starts_with("Cannot remove class `m` (name mud, cost 7.5): "),
        "{}",
        ed.message()
    );
    assert_eq!(ed.doc(), &costly);
    // A new class, unused: removed, and the brush goes back to free.
    send(&mut ed, [ch('+')]);
    answer(&mut ed, "~ 9 swamp");
    assert_eq!(ed.doc().terrain().len(), 4);
    assert_eq!(ed.brush(), 5);
    send(&mut ed, [ch('-')]);
    assert_eq!(ed.doc(), &costly);
    assert_eq!(ed.brush(), 1);
    assert!(
        ed.message()
            .starts_with("Removed terrain class `~` (name swamp, cost 9)"),
        "{}",
        ed.message()
    );
    // Undo: the removal, the addition, the cost.
    send(&mut ed, [ch('u')]);
    assert_eq!(ed.doc().terrain().len(), 4);
    send(&mut ed, [ch('u')]);
    assert_eq!(ed.doc(), &costly);
    send(&mut ed, [ch('u')]);
    assert_eq!(ed.doc(), &opened);
    // A class removed from the middle of the list: the later ones keep their cells.
    send(&mut ed, [ch('+')]);
    answer(&mut ed, "a 2");
    send(&mut ed, [ch('+')]);
    answer(&mut ed, "b 3");
    // Paint one cell with b (the brush now), away from the start and the goal.
    send(&mut ed, [ch('j'), ch('j'), ch('j'), ch(' ')]);
    let (r, c) = ed.cursor();
    assert_eq!(ed.doc().cell(r, c), Some('b'), "{}", ed.message());
    send(&mut ed, [ch('6'), ch('-'), ch('4')]);
    let names: Vec<&str> = ed.doc().terrain().iter().map(|t| t.name.as_str()).collect();
    assert_eq!(names, ["mud", "river", "bridge", "terrain b"]);
    assert_eq!(ed.doc().cell(r, c), Some('b'));
    let world = hiirl::world::map_file::parse_world(&ed.doc().to_ron(), "x").expect("loads");
    assert_eq!(
        cost_at(&world, r, c),
        3.0,
        "the b cell keeps its class's cost"
    );
}

/// `R` resizes at the right and bottom: new cells are free; a size that would cut off the
/// start, the goal, a star or a start is refused; out of range is refused; `u` undoes it.
#[test]
fn resizing_adds_and_cuts_at_the_right_and_bottom() {
    let mut ed = Editor::open(Path::new("maps/grid12.ron"), (16, 16)).expect("opens");
    send(&mut ed, [Event::Resize(120, 45)]);
    let opened = ed.doc().clone();
    let (rows, cols) = opened.grid_size();
    send(&mut ed, [ch('R')]);
    assert_eq!(prompt(&ed).0, format!("{cols}x{rows}"));
    let erase = |ed: &mut Editor| {
        let n = prompt(ed).0.chars().count();
        send(ed, times(KeyCode::Backspace, n));
    };
    erase(&mut ed);
    answer(&mut ed, &format!("{}x{}", cols + 1, rows + 2));
    assert_eq!(ed.mode(), &Mode::Normal, "{}", ed.message());
    assert_eq!(ed.doc().grid_size(), (rows + 2, cols + 1));
    for r in 0..rows + 2 {
        for c in 0..cols + 1 {
            let want = if r < rows && c < cols {
                opened.cell(r, c)
            } else {
                Some('.')
            };
            assert_eq!(ed.doc().cell(r, c), want, "({r}, {c})");
        }
    }
    assert!(
        matches!(ed.check(), Check::Loads { .. }),
        "{:?}",
        ed.check()
    );
    // The cursor goes to the new corner; a star there; shrinking back would cut it off.
    send(&mut ed, times(KeyCode::Down, rows + 2));
    send(&mut ed, times(KeyCode::Right, cols + 1));
    assert_eq!(ed.cursor(), (rows + 1, cols));
    send(&mut ed, [ch('*'), ch('R')]);
    let grown = ed.doc().clone();
    erase(&mut ed);
    answer(&mut ed, &format!("{cols}x{rows}"));
    let why = prompt(&ed).1.expect("refused");
    assert!(
        why.contains(&format!("a star at ({}, {cols})", rows + 1)),
        "{why}"
    );
    assert_eq!(ed.doc(), &grown);
    for (typed, says) in [
        ("1x5", "out of range"),
        ("257x4", "out of range"),
        ("12", "not a size"),
        ("ax3", "not a size"),
    ] {
        erase(&mut ed);
        answer(&mut ed, typed);
        let why = prompt(&ed).1.expect("refused");
        assert!(why.contains(says), "{typed}: {why}");
        assert_eq!(ed.doc(), &grown);
    }
    send(&mut ed, [key(KeyCode::Esc), ch('*')]);
    // Without the star, back to the opened size: the cursor comes inside.
    send(&mut ed, [ch('R')]);
    erase(&mut ed);
    answer(&mut ed, &format!("{cols}x{rows}"));
    assert_eq!(ed.doc(), &opened);
    assert_eq!(ed.cursor(), (rows - 1, cols - 1));
    // Cutting off the goal (grid12's is inside the last row or column) is refused.
    send(&mut ed, [ch('R')]);
    erase(&mut ed);
    answer(&mut ed, "2x2");
    let why = prompt(&ed).1.expect("refused");
    assert!(why.contains("the goal at ("), "{why}");
    send(&mut ed, [key(KeyCode::Esc)]);
    // Undo: the shrink, the star off, the star, the growth.
    send(&mut ed, times(KeyCode::Char('u'), 4));
    assert_eq!(ed.doc(), &opened);
    assert_eq!(ed.message(), "Undone; 0 more to undo.");
}

/// A prompt types no control chords (Ctrl-S is not an `s`), an emptied cost prompt keeps the
/// cost, and a shrink that cuts painted cells says how many (undo brings them back).
#[test]
fn prompts_ignore_chords_keep_an_empty_cost_and_a_shrink_counts_its_cut() {
    let mut ed = Editor::open(Path::new("maps/terrain16.ron"), (16, 16)).expect("opens");
    send(&mut ed, [Event::Resize(120, 45)]);
    let opened = ed.doc().clone();
    send(&mut ed, [ch('+'), ch('~'), ctrl('s'), ctrl('c')]);
    assert_eq!(prompt(&ed).0, "~");
    send(&mut ed, [key(KeyCode::Esc)]);
    // The first class's cost prompt, emptied: Enter keeps the cost.
    send(&mut ed, [ch('3'), ch('c')]);
    let n = prompt(&ed).0.chars().count();
    assert!(n > 0, "the cost prompt starts at the current cost");
    send(&mut ed, times(KeyCode::Backspace, n));
    send(&mut ed, [key(KeyCode::Enter)]);
    assert_eq!(ed.mode(), &Mode::Normal, "{}", ed.message());
    assert_eq!(ed.message(), "Cost unchanged.");
    assert_eq!(ed.doc(), &opened);
    // Grow by one column, wall its cells off, shrink back: the walls cut are counted.
    let (rows, cols) = opened.grid_size();
    send(&mut ed, [ch('R')]);
    let typed = prompt(&ed).0.chars().count();
    send(&mut ed, times(KeyCode::Backspace, typed));
    answer(&mut ed, &format!("{}x{rows}", cols + 1));
    send(&mut ed, times(KeyCode::Right, cols + 1));
    send(&mut ed, [ch('1'), ch(' '), key(KeyCode::Down), ch(' ')]);
    send(&mut ed, [ch('R')]);
    let typed = prompt(&ed).0.chars().count();
    send(&mut ed, times(KeyCode::Backspace, typed));
    answer(&mut ed, &format!("{cols}x{rows}"));
    assert_eq!(
        ed.message(),
        format!("The grid is {cols}x{rows}; 2 painted cells were cut off (u undoes).")
    );
    assert_eq!(ed.doc(), &opened);
    send(&mut ed, [ch('u')]);
    assert_eq!(ed.doc().cell(0, cols), Some('#'));
}

/// Tab and Shift-Tab step through every brush, wall to the last class and round, so a class
/// beyond the number keys whose character is another key's is still reachable.
#[test]
fn tab_steps_through_every_brush() {
    let mut ed = Editor::open(Path::new("maps/terrain16.ron"), (16, 16)).expect("opens");
    send(&mut ed, [Event::Resize(120, 45)]);
    // terrain16 has 3 classes; five more make 8, and a ninth named by `h` (a move key).
    for (i, c) in ['v', 'w', 'x', 'y', 'z', 'h'].into_iter().enumerate() {
        send(&mut ed, [ch('+')]);
        answer(&mut ed, &format!("{c} {}", i + 2));
        assert_eq!(ed.mode(), &Mode::Normal, "{}", ed.message());
    }
    let n = 2 + ed.doc().terrain().len();
    assert_eq!(n, 11);
    send(&mut ed, [ch('1')]);
    let mut seen = vec![ed.brush()];
    for _ in 1..n {
        send(&mut ed, [key(KeyCode::Tab)]);
        seen.push(ed.brush());
    }
    assert_eq!(seen, (0..n as u8).collect::<Vec<_>>());
    assert_eq!(ed.message(), "Brush: terrain h.");
    send(&mut ed, [key(KeyCode::Tab)]);
    assert_eq!(ed.brush(), 0, "after the last class, the wall again");
    send(&mut ed, [key(KeyCode::BackTab)]);
    assert_eq!(ed.brush(), 10);
    send(&mut ed, [key(KeyCode::BackTab)]);
    assert_eq!(ed.brush(), 9);
}

/// The add-class prompt in the status line, after a refused Enter: the text and the loader's
/// sentence.
#[test]
fn editor_prompt_snapshot() {
    let mut ed = Editor::open(Path::new("maps/terrain16.ron"), (16, 16)).expect("opens");
    send(&mut ed, [Event::Resize(120, 45), ch('+')]);
    answer(&mut ed, "m 20 river");
    let t = draw(&ed, 120, 45);
    insta::assert_snapshot!("editor_add_class_prompt", t.backend());
}

/// Random typing into the three prompts, Enter included, drawn after each: no panic, and the
/// check always agrees with the loader.
#[test]
fn prompts_take_any_typing() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    // Prompt keys and their answers' characters, and moves, so that a resize can shrink the
    // grid under the cursor.
    let alphabet: Vec<char> = "+cR-u3 ~x.#S0123456789e-inf\u{e9}\u{7f}jjjlll"
        .chars()
        .collect();
    let mut ed = Editor::open(Path::new("maps/terrain16.ron"), (16, 16)).expect("opens");
    send(&mut ed, [Event::Resize(120, 45)]);
    for i in 0..1500 {
        let ev = match rng.random_range(0..10) {
            0 => key(KeyCode::Enter),
            1 => key(KeyCode::Backspace),
            2 if rng.random_range(0..4) == 0 => key(KeyCode::Esc),
            _ => ch(alphabet[rng.random_range(0..alphabet.len())]),
        };
        let _ = ed.update(ev);
        if i % 16 == 0 {
            let _ = draw(&ed, 120, 45);
        }
        let (rows, cols) = ed.doc().grid_size();
        assert!(ed.cursor().0 < rows && ed.cursor().1 < cols);
        assert!(usize::from(ed.brush()) < 2 + ed.doc().terrain().len());
        if i % 50 == 0 {
            let loads = hiirl::world::map_file::parse_world(&ed.doc().to_ron(), "x").is_ok();
            assert_eq!(matches!(ed.check(), Check::Loads { .. }), loads);
        }
    }
}

/// H1: a save keeps every one of the map's `settings` (all nine set here; a new field of
/// `Settings` breaks this literal until it is set too), `subgoal_tolerance` included.
#[test]
fn a_save_keeps_every_setting_of_the_map() {
    use hiirl::world::map_file::Settings;
    let every = Settings {
        step_thr: Some(5),
        cost_thr: Some(2.5),
        subgoal_tolerance: Some(2),
        gamma: Some(0.97),
        lr: Some(0.004),
        iters: Some(30),
        lambda: Some(2.0),
        alpha_lambda: Some(0.9),
        lambda_min: Some(0.5),
    };
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("m.ron");
    let text = std::fs::read_to_string("maps/grid12.ron").expect("grid12");
    let set = "    settings: (step_thr: Some(5), cost_thr: Some(2.5), subgoal_tolerance: Some(2), \
               gamma: Some(0.97), lr: Some(0.004), iters: Some(30), lambda: Some(2.0), \
               alpha_lambda: Some(0.9), lambda_min: Some(0.5)),\n)";
    let text = text
        .trim_end()
        .strip_suffix(')')
        .expect("ends with )")
        .to_string()
        + set;
    std::fs::write(&path, text).expect("write");
    assert_eq!(load_world(&path).expect("loads").settings, every);
    let mut ed = Editor::open(&path, (4, 4)).expect("opens");
    send(
        &mut ed,
        [
            Event::Resize(120, 40),
            ch('2'),
            ch('j'),
            ch('j'),
            ch('l'),
            ch(' '),
            ctrl('s'),
        ],
    );
    assert!(!ed.dirty(), "saved: {}", ed.message());
    assert_eq!(load_world(&path).expect("saved map loads").settings, every);
}

/// grid12 copied into `dir` as `name`.
fn grid12_in(dir: &Path, name: &str) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::copy("maps/grid12.ron", &path).expect("copy grid12");
    path
}

/// H9: a second signal keeps its edits in a new recovery file beside the first, and opening
/// the map says that one exists and how to use it.
#[test]
fn a_second_signal_keeps_the_first_recovery_file_and_open_names_it() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = grid12_in(dir.path(), "m.ron");
    let mut ed = Editor::open(&path, (4, 4)).expect("opens");
    send(
        &mut ed,
        [
            Event::Resize(120, 40),
            ch('1'),
            ch('j'),
            ch('j'),
            ch('l'),
            ch(' '),
            Event::Signal(1),
        ],
    );
    let first = dir.path().join("m.ron.unsaved");
    assert_eq!(
        ed.recovered(),
        Some(format!("unsaved changes kept in {}", first.display()).as_str())
    );
    let kept = std::fs::read(&first).expect("first recovery file");
    let mut again = Editor::open(&path, (4, 4)).expect("opens");
    assert!(
        again.message().contains(&format!(
            "Unsaved edits of an earlier session are in {}",
            first.display()
        )),
        "{}",
        again.message()
    );
    send(
        &mut again,
        [
            Event::Resize(120, 40),
            ch('1'),
            ch('j'),
            ch('j'),
            ch('l'),
            ch('l'),
            ch(' '),
            Event::Signal(1),
        ],
    );
    let second = dir.path().join("m.ron.unsaved-2");
    assert!(
        again
            .recovered()
            .is_some_and(|n| n.ends_with("m.ron.unsaved-2")),
        "{:?}",
        again.recovered()
    );
    assert_eq!(
        std::fs::read(&first).unwrap(),
        kept,
        "the first recovery file was overwritten"
    );
    assert_ne!(std::fs::read(&second).unwrap(), kept);
    let third = Editor::open(&path, (4, 4)).expect("opens");
    assert!(
        third.message().contains("(and 1 more, numbered)"),
        "{}",
        third.message()
    );
}

/// M1: Ctrl-S on a symlinked map writes the file it points to, keeping the link and the mode.
#[test]
fn a_save_through_a_symlink_writes_its_target_and_keeps_the_mode() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::create_dir(dir.path().join("real")).unwrap();
    let real = grid12_in(&dir.path().join("real"), "t.ron");
    std::fs::set_permissions(&real, std::fs::Permissions::from_mode(0o640)).unwrap();
    let link = dir.path().join("link.ron");
    std::os::unix::fs::symlink("real/t.ron", &link).unwrap();
    let before = std::fs::read(&real).unwrap();
    let mut ed = Editor::open(&link, (4, 4)).expect("opens");
    send(
        &mut ed,
        [
            Event::Resize(120, 40),
            ch('1'),
            ch('j'),
            ch('j'),
            ch('l'),
            ch(' '),
            ctrl('s'),
        ],
    );
    assert!(!ed.dirty(), "{}", ed.message());
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink(),
        "the link was replaced"
    );
    assert_ne!(
        std::fs::read(&real).unwrap(),
        before,
        "the target is unchanged"
    );
    assert_eq!(
        std::fs::metadata(&real).unwrap().permissions().mode() & 0o777,
        0o640
    );
}

/// M2: a map changed on disk since it was opened is not overwritten by Ctrl-S without asking:
/// the first Ctrl-S says so, a second one overwrites.
#[test]
fn a_save_over_changes_made_on_disk_asks_first() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = grid12_in(dir.path(), "m.ron");
    let mut ed = Editor::open(&path, (4, 4)).expect("opens");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("description: \"", "description: \"EXTERNAL ");
    std::fs::write(&path, &text).unwrap();
    send(
        &mut ed,
        [
            Event::Resize(120, 40),
            ch('1'),
            ch('j'),
            ch('j'),
            ch('l'),
            ch(' '),
            ctrl('s'),
        ],
    );
    assert!(ed.dirty());
    assert!(
        ed.message().starts_with("Not saved: ") && ed.message().contains("changed on disk"),
        "{}",
        ed.message()
    );
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        text,
        "the other program's changes were lost"
    );
    send(&mut ed, [ctrl('s')]);
    assert!(!ed.dirty(), "{}", ed.message());
    assert!(!std::fs::read_to_string(&path).unwrap().contains("EXTERNAL"));
    // Its own save is not a change on disk: the next Ctrl-S saves at once.
    send(&mut ed, [ch('u'), ctrl('s')]);
    assert!(!ed.dirty(), "{}", ed.message());
}

/// M7: where nothing can be written beside the map, the unsaved edits go to the temporary
/// folder, and the note says where.
#[test]
fn unsaved_edits_fall_back_to_the_temporary_folder() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("gone").join("m.ron");
    let mut ed = Editor::open(&path, (4, 3)).expect("new");
    send(&mut ed, [ch('1'), ch('l'), ch(' '), Event::Signal(15)]);
    let note = ed.recovered().expect("a note").to_string();
    let kept = note
        .strip_prefix("unsaved changes kept in ")
        .unwrap_or_else(|| panic!("{note}"));
    let kept = Path::new(kept);
    assert!(kept.starts_with(std::env::temp_dir()), "{note}");
    assert!(std::fs::read_to_string(kept)
        .unwrap()
        .contains("\"S#..\", // 0"));
    std::fs::remove_file(kept).unwrap();
}

/// L9, M11: a symlink loop is refused instead of opened as a new map, and the orphaned
/// temporary files of a killed save are swept when the map is opened.
#[test]
fn a_symlink_loop_is_refused_and_orphaned_temporary_files_are_swept() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (a, b) = (dir.path().join("loop1.ron"), dir.path().join("loop2.ron"));
    std::os::unix::fs::symlink(&b, &a).unwrap();
    std::os::unix::fs::symlink(&a, &b).unwrap();
    let Err(err) = Editor::open(&a, (4, 4)) else {
        panic!("a symlink loop opened");
    };
    assert!(err.to_string().contains("symbolic links"), "{err}");
    let path = grid12_in(dir.path(), "m.ron");
    let orphan = dir.path().join(".m.ron.tmp-4000000000");
    std::fs::write(&orphan, "half a map").unwrap();
    let mine = dir
        .path()
        .join(format!(".m.ron.tmp-{}", std::process::id()));
    Editor::open(&path, (4, 4)).expect("opens");
    assert!(!orphan.exists(), "the orphan is still there");
    assert!(!mine.exists());
}

/// L7: `S` on the goal and `G` on the start are refused with a sentence; neither marker is lost.
#[test]
fn start_and_goal_do_not_overwrite_each_other() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("sg.ron");
    let mut ed = Editor::open(&path, (4, 3)).expect("new");
    let find = |ed: &Editor, m: char| {
        (0..3)
            .flat_map(|r| (0..4).map(move |c| (r, c)))
            .find(|&(r, c)| ed.doc().cell(r, c) == Some(m))
    };
    let (start, goal) = (
        find(&ed, 'S').expect("start"),
        find(&ed, 'G').expect("goal"),
    );
    // The cursor starts at (0, 0); walk to the goal and press S.
    let mut keys = vec![Event::Resize(120, 40)];
    keys.extend(std::iter::repeat_n(ch('j'), goal.0));
    keys.extend(std::iter::repeat_n(ch('l'), goal.1));
    keys.push(ch('S'));
    send(&mut ed, keys);
    assert!(
        ed.message().contains("the start cannot go on it"),
        "{}",
        ed.message()
    );
    assert_eq!((find(&ed, 'S'), find(&ed, 'G')), (Some(start), Some(goal)));
}

/// A prompt opens with the old value selected: the first character typed replaces it (`c`, `3`,
/// `0`, Enter on river's 20 gives 30, not 200), Right keeps it to edit, Backspace clears it.
#[test]
fn a_prompt_replaces_its_selected_old_value_and_right_keeps_it() {
    let mut ed = Editor::open(Path::new("maps/terrain16.ron"), (16, 16)).expect("opens");
    send(&mut ed, [Event::Resize(120, 45)]);
    // River is the second class: brush 4.
    send(&mut ed, [ch('4'), ch('c')]);
    assert_eq!(prompt(&ed).0, "20");
    answer(&mut ed, "30");
    assert_eq!(ed.mode(), &Mode::Normal, "{}", ed.message());
    assert_eq!(ed.doc().terrain()[1].cost, Some(30.0));
    assert_eq!(ed.message(), "The cost of `r` (river) is 30.");
    // Right keeps the old value: typing appends.
    send(&mut ed, [ch('c'), key(KeyCode::Right)]);
    answer(&mut ed, "5");
    assert_eq!(ed.doc().terrain()[1].cost, Some(305.0));
    // Backspace on the selected value clears all of it.
    send(&mut ed, [ch('n'), key(KeyCode::Backspace)]);
    assert_eq!(prompt(&ed).0, "");
    answer(&mut ed, "renamed");
    assert_eq!(ed.doc().name, "renamed");
}

/// `r` renames the brush's class and `N` edits the description, each checked as the loader
/// checks them (a name another class has, an empty name, a description too long are refused
/// with the prompt kept); a saved map loads with both.
#[test]
fn a_class_is_renamed_and_the_description_edited_as_the_loader_allows() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("t.ron");
    std::fs::copy("maps/terrain16.ron", &path).expect("copy");
    let mut ed = Editor::open(&path, (16, 16)).expect("opens");
    send(&mut ed, [Event::Resize(120, 45)]);
    send(&mut ed, [ch('r')]);
    assert_eq!(ed.message(), NO_CLASS_BRUSH, "brush 1 is no class");
    send(&mut ed, [ch('3'), ch('r')]);
    assert_eq!(prompt(&ed).0, "mud");
    answer(&mut ed, "river");
    let why = prompt(&ed).1.expect("a name another class has is refused");
    assert!(why.contains("names must differ"), "{why}");
    send(
        &mut ed,
        [key(KeyCode::Esc), ch('r'), key(KeyCode::Backspace)],
    );
    answer(&mut ed, "  ");
    assert!(prompt(&ed).1.is_some(), "an empty name is refused");
    send(&mut ed, [key(KeyCode::Esc), ch('r')]);
    answer(&mut ed, "swamp");
    assert_eq!(ed.mode(), &Mode::Normal, "{}", ed.message());
    assert_eq!(ed.message(), "Class `m` is named swamp.");
    assert_eq!(ed.doc().terrain()[0].name, "swamp");
    send(&mut ed, [ch('N')]);
    answer(&mut ed, &"x".repeat(1001));
    let why = prompt(&ed).1.expect("a description too long is refused");
    assert!(why.contains("1000"), "{why}");
    send(&mut ed, [key(KeyCode::Esc), ch('N')]);
    answer(&mut ed, "Mud, a river and a new word.");
    assert_eq!(ed.mode(), &Mode::Normal, "{}", ed.message());
    send(&mut ed, [ctrl('s')]);
    assert!(ed.message().starts_with("Saved "), "{}", ed.message());
    let world = load_world(&path).expect("the saved map loads");
    assert_eq!(world.description, "Mud, a river and a new word.");
    let Geometry::Grid(g) = &world.layout else {
        panic!("not a grid");
    };
    assert_eq!(g.terrains[0].name, "swamp");
}

/// "Added terrain class `~` (name terrain ~, cost 20)": the class by its character, then its
/// name and cost; a drag says how many cells its whole stroke changed.
#[test]
fn an_added_class_reads_well_and_a_stroke_counts_all_its_cells() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut ed = Editor::open(&dir.path().join("new.ron"), (20, 6)).expect("a new map");
    send(&mut ed, [Event::Resize(140, 45), ch('+')]);
    answer(&mut ed, "~ 20");
    assert!(
        ed.message()
            .starts_with("Added terrain class `~` (name terrain ~, cost 20); it is the brush"),
        "{}",
        ed.message()
    );
    // A drag along row 2 from column 1 to 16: 16 cells in one stroke.
    let (x0, y) = screen_of(&ed, 2, 1);
    let (x1, _) = screen_of(&ed, 2, 16);
    send(
        &mut ed,
        [mouse(MouseEventKind::Down(MouseButton::Left), x0, y)],
    );
    let step = (x1 - x0) / 15;
    for k in 1..=15 {
        send(
            &mut ed,
            [mouse(
                MouseEventKind::Drag(MouseButton::Left),
                x0 + k * step,
                y,
            )],
        );
    }
    send(
        &mut ed,
        [mouse(MouseEventKind::Up(MouseButton::Left), x1, y)],
    );
    assert_eq!(
        (1..=16)
            .filter(|&c| ed.doc().cell(2, c) == Some('~'))
            .count(),
        16
    );
    assert!(
        ed.message().starts_with("Painted 16 cells"),
        "{}",
        ed.message()
    );
}

/// One size notation, columns x rows: a new 34x2 map is "34x2" in the editor's title and in
/// `hiirl info`'s summary.
#[test]
fn sizes_read_columns_by_rows_in_the_editor_and_in_info() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("wide.ron");
    let mut ed = Editor::open(&path, (34, 2)).expect("a new map");
    send(&mut ed, [Event::Resize(200, 45)]);
    assert_eq!(ed.doc().grid_size(), (2, 34), "(rows, cols)");
    let t = draw(&ed, 200, 45);
    let top: String = (0..200)
        .map(|x| t.backend().buffer()[(x, 0)].symbol().to_string())
        .collect();
    assert!(top.contains("34x2 grid"), "{top}");
    send(&mut ed, [ch('l'), ch('T'), ctrl('s')]);
    assert!(ed.message().starts_with("Saved "), "{}", ed.message());
    let world = load_world(&path).expect("loads");
    assert_eq!(hiirl::world::summary::summarise(&world).kind, "grid 34x2");
}

/// L8: the name prompt refuses a bidirectional control or a zero-width character where it is
/// typed (the loader refuses them too): the prompt stays open with the reason, the name as it was.
#[test]
fn the_name_prompt_refuses_invisible_formatting_characters() {
    let mut ed = Editor::open(Path::new("maps/grid12.ron"), (12, 12)).expect("opens");
    send(&mut ed, [Event::Resize(120, 45), ch('n')]);
    for _ in 0..10 {
        send(&mut ed, [key(KeyCode::Backspace)]);
    }
    answer(&mut ed, "evil\u{202e}gnp.ron");
    let (text, error) = prompt(&ed);
    assert_eq!(text, "evil\u{202e}gnp.ron");
    let error = error.expect("refused");
    assert!(error.contains("U+202E, a bidirectional control"), "{error}");
    assert_eq!(ed.doc().name, "grid12");
    send(&mut ed, [key(KeyCode::Esc), ch('n')]);
    for _ in 0..10 {
        send(&mut ed, [key(KeyCode::Backspace)]);
    }
    answer(&mut ed, "a\u{200b}b");
    assert!(prompt(&ed)
        .1
        .is_some_and(|e| e.contains("U+200B, a zero-width character")));
    send(&mut ed, [key(KeyCode::Esc), ch('n')]);
    for _ in 0..10 {
        send(&mut ed, [key(KeyCode::Backspace)]);
    }
    answer(&mut ed, "plain");
    assert_eq!(ed.mode(), &Mode::Normal, "{}", ed.message());
    assert_eq!(ed.doc().name, "plain");
}
