//! What a person sees at the terminal sizes people use (80x24, 120x45, 200x60): the world
//! scaled to fit, the mouse following the scale, the chart, the counters, the test rollouts,
//! the finish offer, the summary and click-to-drive on the parking lot.

use hiirl::teach::Method;
use hiirl::tui::app::App;
use hiirl::tui::event::Event;
use hiirl::tui::ui::geometry::ViewKind;
use hiirl::tui::ui::world::WALL;
use hiirl::world::map_file::load_world;
use hiirl::world::paths;
use hiirl::world::{Geometry, StateId, World};
use ratatui::backend::TestBackend;
use ratatui::buffer::Buffer;
use ratatui::crossterm::event::{KeyModifiers, MouseButton, MouseEvent, MouseEventKind};
use ratatui::Terminal;
use std::path::Path;
use std::sync::Arc;

/// The sizes every screen is checked at.
const SIZES: [(u16, u16); 3] = [(80, 24), (120, 45), (200, 60)];

fn world(name: &str) -> Arc<World> {
    let path = format!("maps/{name}.ron");
    Arc::new(load_world(Path::new(&path)).unwrap_or_else(|e| panic!("{path}: {e}")))
}

fn app_at(name: &str, w: u16, h: u16) -> App {
    let mut app = App::new(world(name), Method::HiIrl, 1, false);
    let _ = app.update(Event::Resize(w, h));
    app
}

fn draw(app: &App, w: u16, h: u16) -> Terminal<TestBackend> {
    let mut t = Terminal::new(TestBackend::new(w, h)).expect("test backend");
    t.draw(|f| f.render_widget(app, f.area())).expect("draw");
    t
}

fn mouse(kind: MouseEventKind, column: u16, row: u16) -> Event {
    Event::Mouse(MouseEvent {
        kind,
        column,
        row,
        modifiers: KeyModifiers::NONE,
    })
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
        .all(|p| buf[p].symbol() == "█" && buf[p].fg == WALL)
}

/// The world fills the screen: each map and size is snapshotted, and on grids a cell spans
/// `2k x k` terminal cells for the largest k that fits (worked out by hand per size).
#[test]
fn world_fills_the_screen_at_each_size() {
    // (map, size, grid rows per cell or parking pixels per column; None: too small).
    let want: [(&str, [Option<usize>; 3]); 3] = [
        ("grid12", [Some(1), Some(3), Some(4)]),
        ("grid32", [None, Some(1), Some(1)]),
        ("parking", [Some(7), Some(4), Some(3)]),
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
                        Geometry::Parking(_) => unreachable!(),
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
