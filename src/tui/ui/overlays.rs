//! The help overlay, the quit question and the too-small message.

use crate::tui::app::keys::{help_rows, HELP_WIDTH};
use crate::tui::app::App;
use crate::tui::geometry::min_size;
use crate::tui::kit::dialog::render_confirm as render_confirm_dialog;
pub(crate) use crate::tui::kit::dialog::render_key_help;
pub(crate) use crate::tui::kit::layout::centered;
use crate::tui::kit::theme::theme;
use ratatui::buffer::Buffer;
use ratatui::layout::{HorizontalAlignment, Rect};
use ratatui::style::Stylize;
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Clear, Paragraph, Widget, Wrap};

/// The help overlay: the rows of the key table ([`crate::tui::app::keys::KEYS`]), scrolled as
/// the person scrolled it.
pub(crate) fn render_help(app: &App, area: Rect, buf: &mut Buffer) {
    let rows: Vec<_> = help_rows().collect();
    let scroll = app.view().help_scroll;
    render_key_help(area, buf, &rows, " Keys (? closes) ", HELP_WIDTH, scroll);
}

/// "42 s", "3 min 12 s", "1 h 05 min".
pub(crate) fn duration_text(d: std::time::Duration) -> String {
    let s = d.as_secs();
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        _ => format!("{} h {:02} min", s / 3600, s % 3600 / 60),
    }
}

/// Who gave the demonstrations `ds`: ", by you", ", by the expert" or ", 1 by you, 2 by the
/// expert" (nothing when there are none).
fn givers(ds: &[&crate::teach::protocol::DemoRecord]) -> String {
    let you = (ds.iter())
        .filter(|d| d.giver == crate::teach::Giver::Person)
        .count();
    match (you, ds.len() - you) {
        (0, 0) => String::new(),
        (_, 0) => ", by you".into(),
        (0, _) => ", by the expert".into(),
        (y, e) => format!(", {y} by you, {e} by the expert"),
    }
}

/// The summary's lines: what was given, what was asked, how the agent does, time and save.
pub(crate) fn summary_lines(app: &App) -> Vec<Line<'static>> {
    let p = app.protocol();
    let (full, partial): (Vec<_>, Vec<_>) = p.demos().iter().partition(|d| d.request.is_none());
    let steps = |ds: &[&crate::teach::protocol::DemoRecord]| -> usize {
        ds.iter().map(|d| d.traj.len()).sum()
    };
    let by_you = partial
        .iter()
        .filter(|d| d.giver == crate::teach::Giver::Person)
        .count();
    let test = match super::chart::latest_text(app) {
        Some(t) => {
            let reached = p.curve().last().map_or(0, |c| c.eval.reached);
            format!(
                "{t} ({reached}/{} test tasks reached)",
                app.world().task.test_starts.len()
            )
        }
        None => "no round trained".into(),
    };
    // The verdict on the whole curve, in the words `replay`, `sessions` and summary.md use.
    let verdict = crate::teach::Verdict::of_points(
        crate::teach::verdict::Measure::of_world(app.world()),
        p.curve(),
        app.oracle_cost(),
    );
    let [ratio, stable] = verdict.rows().map(|(k, v)| row(&capitalised(k), v));
    // The person's effort in one block (teach's ledger, carried through --load).
    let effort = app
        .ledger()
        .summary_rows()
        .into_iter()
        .map(|(k, v)| row(k, v));
    let mut lines = vec![
        row(
            "Last round",
            match p.curve().last() {
                Some(c) => format!(
                    "{} of {} (round 0 learned from the full demonstrations)",
                    c.round,
                    p.config().rounds
                ),
                None => format!("none trained (of {})", p.config().rounds),
            },
        ),
        row(
            "Full demonstrations",
            format!("{} ({} steps{})", full.len(), steps(&full), givers(&full)),
        ),
        row(
            "Partial ones",
            format!("{} ({} steps)", partial.len(), steps(&partial)),
        ),
        row(
            "Requests answered",
            format!(
                "{} ({by_you} by you, {} by the expert)",
                partial.len(),
                partial.len() - by_you
            ),
        ),
        row("Test tasks", test),
        ratio,
        stable,
    ];
    lines.extend(effort);
    lines.extend(closing_rows(app));
    lines
}

/// One summary row: its name right-aligned, then its value.
fn row(k: &str, v: String) -> Line<'static> {
    Line::from(vec![
        Span::styled(format!("{k:>22}  "), theme().key),
        Span::raw(v),
    ])
}

/// The summary's last rows: the wall time, where it was saved, the keys.
fn closing_rows(app: &App) -> [Line<'static>; 4] {
    let saved = match app.saved_to() {
        Some(path) => path.to_string(),
        None => "not saved yet (Ctrl-S saves)".into(),
    };
    [
        row(
            "Wall time",
            format!("{} (this sitting)", duration_text(app.elapsed())),
        ),
        row("Saved to", saved),
        Line::from(""),
        Line::from("q quits · Esc shows the map · n test rollouts · t test starts".bold()),
    ]
}

/// `k` with its first letter in capitals ("final ratio" as a row name: "Final ratio").
fn capitalised(k: &str) -> String {
    let mut c = k.chars();
    c.next()
        .map_or(String::new(), |f| f.to_uppercase().chain(c).collect())
}

/// The summary at the end of a session, over the screen (Esc hides it to show the map).
pub(crate) fn render_summary(app: &App, area: Rect, buf: &mut Buffer) {
    let lines = summary_lines(app);
    let w = lines.iter().map(Line::width).max().unwrap_or(0) as u16 + 4;
    let rect = centered(area, w.max(50), lines.len() as u16 + 2);
    Clear.render(rect, buf);
    Paragraph::new(lines)
        .wrap(Wrap { trim: false })
        .block(Block::bordered().title(Line::from(format!(
            " Session summary · {} · {} ",
            app.world().name,
            app.protocol().method().label()
        ))))
        .render(rect, buf);
}

/// The quit question (the toolkit's dialog, as in the editor).
pub(crate) fn render_confirm(area: Rect, buf: &mut Buffer) {
    render_confirm_dialog(area, buf, "Save the session before quitting?");
}

/// Shown instead of the picture when the terminal cannot hold the map.
pub(crate) fn render_too_small(app: &App, area: Rect, buf: &mut Buffer) {
    let (w, h) = min_size(app.world());
    let text = vec![
        Line::from("Terminal too small".bold()),
        Line::from(format!(
            "{} needs at least {w} x {h}; this one is {} x {}.",
            app.world().name,
            area.width,
            area.height
        )),
        Line::from("Enlarge the window (or use a smaller font)."),
        Line::from("q quits"),
    ];
    Paragraph::new(text)
        .wrap(Wrap { trim: true })
        .alignment(HorizontalAlignment::Center)
        .render(area, buf);
}
