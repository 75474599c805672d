//! Helpers of the terminal tests (teach's App and the map editor): events, a drawn frame, and
//! stand-in training results.

use hiirl::irl::{soft_value_iteration, PlannerConfig, SoftPlan};
use hiirl::tui::app::App;
use hiirl::tui::event::{Event, WorkerMsg};
use hiirl::world::map_file::load_world;
use hiirl::world::paths::{self, Predecessors, UNREACHED};
use hiirl::world::World;
use ratatui::backend::TestBackend;
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyModifiers, MouseEvent, MouseEventKind};
use ratatui::Terminal;
use std::path::Path;
use std::sync::Arc;

/// A bundled map by short name (`grid12`), shared as the App holds it.
pub fn world(name: &str) -> Arc<World> {
    let path = format!("maps/{name}.ron");
    Arc::new(load_world(Path::new(&path)).unwrap_or_else(|e| panic!("{path}: {e}")))
}

/// A key press without modifiers.
pub fn key(code: KeyCode) -> Event {
    Event::Key(KeyEvent::new(code, KeyModifiers::NONE))
}

/// A character key without modifiers.
pub fn ch(c: char) -> Event {
    key(KeyCode::Char(c))
}

/// Ctrl held with `c`.
pub fn ctrl(c: char) -> Event {
    Event::Key(KeyEvent::new(KeyCode::Char(c), KeyModifiers::CONTROL))
}

/// A mouse event at a terminal cell, without modifiers.
pub fn mouse(kind: MouseEventKind, column: u16, row: u16) -> Event {
    Event::Mouse(MouseEvent {
        kind,
        column,
        row,
        modifiers: KeyModifiers::NONE,
    })
}

/// `app` drawn into a `w` x `h` TestBackend.
pub fn draw(app: &App, w: u16, h: u16) -> Terminal<TestBackend> {
    let mut t = Terminal::new(TestBackend::new(w, h)).expect("test backend");
    t.draw(|f| f.render_widget(app, f.area())).expect("draw");
    t
}

/// What a drawn frame says: every cell's symbol, row after row, as one string.
pub fn screen_text(t: &Terminal<TestBackend>) -> String {
    t.backend()
        .buffer()
        .content()
        .iter()
        .map(|c| c.symbol())
        .collect()
}

/// A policy that walks the shortest paths (reward = minus the distance to the goal): the
/// automated expert standing in for a training result.
pub fn expert_plan(world: &World) -> SoftPlan {
    let mdp = &world.mdp;
    let d = paths::distances_to(mdp, &Predecessors::new(mdp), &mdp.goals);
    let reward: Vec<f64> = d
        .iter()
        .map(|&d| if d == UNREACHED { -1e3 } else { -f64::from(d) })
        .collect();
    soft_value_iteration(mdp, &reward, &PlannerConfig::default())
}

/// A policy that stays put everywhere (a flat reward): it fails every subtask.
pub fn stuck_plan(world: &World) -> SoftPlan {
    soft_value_iteration(
        &world.mdp,
        &vec![0.0; world.mdp.n_states],
        &PlannerConfig::default(),
    )
}

/// The worker's message that round `round` trained to `plan`.
pub fn trained(world: &World, round: usize, plan: SoftPlan) -> Event {
    Event::Worker(WorkerMsg::Trained {
        round,
        iters_run: 60,
        reward: (0..world.mdp.n_states).map(|s| s as f64).collect(),
        plan,
        kept: Vec::new(),
    })
}
