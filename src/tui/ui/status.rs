//! The title bar and the status bar (the latest message and the keys that matter now).

use crate::tui::app::{App, Mode, Screen};
use crate::tui::kit::dialog::CONFIRM_KEYS;
use crate::tui::kit::status::render_status as kit_status;
use crate::tui::kit::theme::theme;
use crate::world::Geometry;
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::Style;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Paragraph, Widget};

/// The top line: map, method, round, demonstration steps.
pub(crate) fn render_title(app: &App, area: Rect, buf: &mut Buffer) {
    let p = app.protocol();
    let mode = if app.watch().auto {
        " · watch mode"
    } else {
        ""
    };
    let line = Line::from(vec![
        Span::styled(" hiirl teach ", Style::new().bold().reversed()),
        Span::raw(format!(
            " {} · {} · round {}/{} · demo steps {}{mode}",
            app.world().name,
            p.method().label(),
            p.round_shown(),
            p.config().rounds,
            p.demo_steps()
        )),
    ]);
    Paragraph::new(line).render(area, buf);
}

/// The keys that matter on the current screen.
pub fn keys_hint(app: &App) -> &'static str {
    if app.mode() == Mode::ConfirmQuit {
        return CONFIRM_KEYS;
    }
    if app.mode() == Mode::Help {
        return "? or Esc closes the help";
    }
    let parking = matches!(app.world().layout, Geometry::Parking(_));
    match app.screen() {
        // Watch mode: the expert draws and marks; the keys that still do something.
        Screen::Drawing { .. } | Screen::Marking if app.watch().auto => {
            "watch mode: the expert answers · e answer now · h heat · p policy · t test starts · ? help · q quit"
        }
        Screen::Drawing { .. } if parking => {
            "↑/w ↓/s forward, back · ←/a →/d turn · click: drive there · ⌫ undo · Enter done · e expert · h heat · ? help · q quit"
        }
        Screen::Drawing { .. } => {
            "arrows/WASD or drag: draw · ⌫ undo · Enter done · e expert · h heat · p policy · ? help · q quit"
        }
        Screen::Marking if parking => {
            "drive the cursor car (arrows) or click · Space star · Enter confirm · e map's stars · ? help · q quit"
        }
        Screen::Marking => {
            "arrows/WASD move · Space or click: star · Enter confirm · e map's stars · ? help · q quit"
        }
        Screen::PickStart => {
            "arrows or click: move the start · Enter pick it · Esc cancel · t test starts · ? help · q quit"
        }
        Screen::Training if app.status().error.as_deref().is_some() => "r retry · h heat · p policy · ? help · q quit",
        Screen::Training if app.more_offered().is_some() => "m teach more · f finish now · c stop round · Tab skip animation · t test starts · h heat · ? help · q quit",
        Screen::Training if app.finish_offered() => "f finish now · c stop round · Tab skip animation · t test starts · n test rollout · h heat · ? help · q quit",
        Screen::Training => "c stop round · Tab skip animation · t test starts · n test rollout · h heat · p policy · ? help · q quit",
        Screen::Done if app.more_offered().is_some() => "m teach more · Esc summary / map · t test starts · n test rollout · h heat · ? help · q quit",
        Screen::Done => "Esc summary / map · t test starts · n test rollout · h heat · p policy · ? help · q quit",
    }
}

/// The status bar: the latest message (wrapped) and the keys of this screen (fitted), drawn by
/// the toolkit as in the editor.
pub(crate) fn render_status(app: &App, area: Rect, buf: &mut Buffer) {
    let t = theme();
    let msg_style =
        if app.status().message.starts_with("Refused") || app.status().error.as_deref().is_some() {
            t.error
        } else {
            t.message
        };
    kit_status(area, buf, &app.status().message, msg_style, keys_hint(app));
}
