//! The side panel's task and training views: what the person is asked, the gauge, the loss, the tries.

use crate::teach::protocol::{struggle_of, Request, Struggle};
use crate::tui::app::{App, Screen};
use crate::tui::kit::layout::wrap;
use crate::tui::kit::terrain::cost_text;
use crate::tui::kit::theme::theme;
use crate::world::Geometry;
use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, Layout as Split, Rect};
use ratatui::style::{Color, Modifier, Style, Stylize};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Gauge, Paragraph, Widget, Wrap};

/// The rows `lines` take wrapped at word boundaries at `width` columns (the toolkit's wrapping,
/// so no blank rows are held back "in case").
pub(crate) fn rows_needed(lines: &[Line], width: u16) -> u16 {
    lines
        .iter()
        .map(|l| {
            let text: String = l.spans.iter().map(|s| s.content.as_ref()).collect();
            wrap(&text, width).len()
        })
        .sum::<usize>()
        .try_into()
        .unwrap_or(u16::MAX)
}

/// The rows the task panel needs at `width` columns, border included. While a path is drawn
/// its steps line is given the rows it takes at its widest, so the panel does not grow a row
/// as the figures lengthen (and the chart below it keeps its rows and its axis).
pub(crate) fn task_rows(app: &App, width: u16) -> u16 {
    let inner = width.saturating_sub(2);
    let rows = |text: String| rows_needed(&[Line::from(text)], inner);
    let more = match (steps_text(app, false), steps_text(app, true)) {
        (Some(now), Some(widest)) => rows(widest).saturating_sub(rows(now)),
        _ => 0,
    };
    rows_needed(&task_content(app).1, inner) + more + 2
}

/// The rows the training panel needs at `width` columns, border and gauge included.
pub(crate) fn training_rows(app: &App, width: u16) -> u16 {
    rows_needed(&training_lines(app), width.saturating_sub(2)) + 3
}

/// What the person is asked to do now (or what the agent is doing).
pub(crate) fn render_task(app: &App, area: Rect, buf: &mut Buffer) {
    let (title, lines) = task_content(app);
    Paragraph::new(lines)
        .wrap(Wrap { trim: true })
        .block(Block::bordered().title(Line::from(format!(" {title} "))))
        .render(area, buf);
}

/// The task panel's title and lines.
fn task_content(app: &App) -> (&'static str, Vec<Line<'static>>) {
    match app.screen() {
        Screen::Drawing { request: None } => (
            "Demonstrate",
            vec![Line::from(match (&app.world().layout, app.draft()) {
                (Geometry::Parking(_), _) => {
                    "Drive the car (magenta) into the empty bay (green outline).".into()
                }
                (Geometry::Grid(_), Some(d)) if d.traj.first() != app.world().mdp.start => {
                    format!(
                        "Draw a full demonstration from {} (@) to the goal G.",
                        app.world().state_label(d.traj.first())
                    )
                }
                _ => "Draw a full demonstration from S to the goal G.".to_string(),
            })]
            .into_iter()
            .chain(steps_line(app))
            .collect(),
        ),
        Screen::Drawing { request: Some(req) } => request_content(app, &req),
        Screen::PickStart => (
            "Teach more",
            vec![
                Line::from("The agent stopped asking, but it is not there yet."),
                Line::from("Pick a start it handles badly: not a test start."),
                Line::from(format!(
                    "Start: {}",
                    app.world().state_label(app.marking().cursor)
                ))
                .bold(),
            ],
        ),
        Screen::Marking => marking_content(app),
        Screen::Training => learning_content(app),
        Screen::Done => (
            "Finished",
            vec![Line::from(format!(
                "Teaching is done after {} demonstration steps.",
                app.protocol().demo_steps()
            ))],
        ),
    }
}

/// The request panel: the subtask, how the agent struggled, what to draw.
fn request_content(app: &App, req: &Request) -> (&'static str, Vec<Line<'static>>) {
    let to = match req.to {
        Some(t) => app.place_name(t),
        None => "the goal".into(),
    };
    (
        "The agent needs help",
        vec![
            Line::from(format!("Subtask: {} → {to}", app.place_name(req.from)))
                .style(theme().failed),
            Line::from(match req.struggle(app.world()) {
                Struggle::Stuck { at, steps } => format!(
                    "It got stuck at {} after {steps} steps (red path).",
                    app.world().state_label(at),
                ),
                Struggle::TooCostly { cost, best } => format!(
                    "It reached {to} at cost {}, best {} (red path).",
                    cost_text(cost),
                    cost_text(best)
                ),
                Struggle::Unsure { disagreement } => format!(
                    "Its route (red) passes, but rewards that fit as well go {disagreement} cells apart."
                ),
            }),
            Line::from(format!("Draw the piece to {to}; e: let the expert.")),
        ]
        .into_iter()
        .chain(steps_line(app))
        .collect(),
    )
}

/// The marking panel: what a star is on this map, and the cursor and star count.
fn marking_content(app: &App) -> (&'static str, Vec<Line<'static>>) {
    (
        "Mark subgoals",
        match &app.world().layout {
            Geometry::Parking(_) => vec![
                Line::from("Put a star on each critical subgoal:"),
                Line::from("a pose of the car (place and heading) every good drive passes."),
                Line::from(format!(
                    "Cursor car: {}",
                    crate::tui::app::draft::pose_text(app.world(), app.marking().cursor)
                )),
                Line::from(format!("Stars: {}", app.marking().marks.len()).bold()),
            ],
            Geometry::Grid(_) | Geometry::Table(_) => vec![
                Line::from("Put a star on each critical subgoal"),
                Line::from("(a cell every good path must pass, such as a gap or a bridge)."),
                Line::from(format!("Stars: {}", app.marking().marks.len()).bold()),
            ],
        },
    )
}

/// The learning panel: whose demonstrations, and the offer to finish or teach on.
fn learning_content(app: &App) -> (&'static str, Vec<Line<'static>>) {
    let mut lines = vec![Line::from(if app.status().error.as_deref().is_some() {
        "Training failed; r retries."
    } else if app.watch().auto {
        "The agent is learning from the expert's demonstrations."
    } else {
        "The agent is learning from your demonstrations."
    })];
    if let Some(why) = app.more_offered() {
        lines.push(Line::from(why).style(theme().error));
    } else if let Some((offer, warns)) = app.finish_offer() {
        let style = if warns { theme().error } else { theme().ok };
        let offer = format!("The last round asked for nothing{offer}");
        lines.push(Line::from(offer).style(style));
    }
    ("Learning", lines)
}

/// The training panel: a gauge for round and iteration, the loss and lambda, the latest tries.
pub(crate) fn render_training(app: &App, area: Rect, buf: &mut Buffer) {
    let t = app.training();
    let p = app.protocol();
    let block = Block::bordered().title(Line::from(" Training "));
    let inner = block.inner(area);
    block.render(area, buf);
    if inner.height == 0 {
        return;
    }
    let [gauge, rest] = Split::vertical([Constraint::Length(1), Constraint::Min(0)]).areas(inner);
    let rounds = p.config().rounds + 1;
    let done_rounds = p.curve().len();
    let frac = if t.running && t.iters > 0 {
        t.iter as f64 / t.iters as f64
    } else {
        0.0
    };
    let ratio = ((done_rounds as f64 + frac) / rounds as f64).clamp(0.0, 1.0);
    // The same round as the title bar's: the round the session is at, of the protocol's limit.
    let label = if t.running && t.iters > 0 {
        format!(
            "round {}/{} · iter {}/{}",
            t.round,
            p.config().rounds,
            t.iter,
            t.iters
        )
    } else if t.running {
        format!("round {}/{} · starting", t.round, p.config().rounds)
    } else {
        format!("round {}/{}", p.round_shown(), p.config().rounds)
    };
    let style = theme().gauge;
    Gauge::default()
        .ratio(ratio)
        .label("")
        .gauge_style(style)
        .render(gauge, buf);
    gauge_label(gauge, buf, &label, ratio, style);
    Paragraph::new(training_lines(app))
        .wrap(Wrap { trim: true })
        .render(rest, buf);
}

/// "Steps so far: 12", once a step is drawn (before that the line says nothing); on a terrain
/// map also the cost so far against the least this piece can cost, since requests are judged
/// on cost there.
fn steps_line(app: &App) -> Option<Line<'static>> {
    steps_text(app, false).map(|t| Line::from(t).bold())
}

/// Steps a drawn path is given room for in the task panel (a longer one may take a row more).
const WIDEST_STEPS: usize = 9_999;
/// The cost a drawn path on terrain is given room for in the task panel.
const WIDEST_COST: f64 = 99_999.5;

/// "Steps so far: 12" (on terrain "Steps so far: 12, cost 30 (least 41)") while a path is
/// drawn, from its first key on: at `widest`, with the steps and the cost it is given room for.
fn steps_text(app: &App, widest: bool) -> Option<String> {
    let d = app.draft()?;
    let steps = if widest { WIDEST_STEPS } else { d.traj.len() };
    let mdp = &app.world().mdp;
    if mdp.unit_costs() {
        return Some(format!("Steps so far: {steps}"));
    }
    let cost = if widest {
        WIDEST_COST
    } else {
        mdp.path_cost(&d.traj.states)
    };
    let least = crate::world::paths::cost_min(mdp, d.traj.first(), &d.to.states(mdp))
        .map_or_else(String::new, |b| format!(" (least {})", cost_text(b)));
    Some(format!(
        "Steps so far: {steps}, cost {}{least}",
        cost_text(cost)
    ))
}

/// What the round's loss tells a person: how well the reward explains the demonstrations, and
/// whether that is getting better this round; `None` before any report (after a resume the
/// worker has not trained yet).
pub fn fit_text(nll: Option<f64>, first: Option<f64>) -> String {
    let Some(nll) = nll.filter(|v| v.is_finite()) else {
        return "Fit to the demonstrations: once a round trains.".into();
    };
    // The loss is the demonstrations' negative log-likelihood under the policy: 0 means the
    // agent takes every demonstrated step for sure.
    if nll < 0.005 {
        return "Fit to the demonstrations: exact (the agent takes every demonstrated step)."
            .into();
    }
    let trend = match first.filter(|f| f.is_finite()) {
        Some(f) if nll < f * 0.99 => format!(", down from {f:.2} this round"),
        Some(f) if nll > f * 1.01 => format!(", up from {f:.2} this round"),
        Some(_) => ", steady this round".into(),
        None => String::new(),
    };
    format!("Fit to the demonstrations: loss {nll:.2}{trend} (0 is exact).")
}

/// The training panel's lines below the gauge: loss and lambda, the state, the latest tries.
fn training_lines(app: &App) -> Vec<Line<'static>> {
    let t = app.training();
    let p = app.protocol();
    let mut lines = vec![Line::from(fit_text(t.nll, t.nll_first))];
    if let Some(l) = t.lambda.filter(|l| l.is_finite()) {
        // lambda divides the failure feature gap: smaller lets failures push the reward harder.
        lines.push(Line::from(format!(
            "Weight of the failures: lambda {l:.0} (smaller pushes harder)."
        )));
    }
    if let Some(e) = app.status().error.as_deref() {
        lines.push(Line::from(format!("error: {e}")).style(theme().error));
    } else if t.running {
        lines.push(Line::from("training… (c stops the round early)").style(theme().message));
    }
    let attempts = p.last_attempts();
    if !attempts.is_empty() {
        lines.push(Line::from("The agent's tries:".bold()));
        // The targets in the protocol's order: the stars after the attempt's start, then the goal.
        let start = attempts[0].traj.first();
        let mut targets: Vec<Option<crate::world::StateId>> = p
            .subgoals()
            .iter()
            .filter(|&&g| g != start)
            .map(|&g| Some(g))
            .collect();
        targets.push(None);
        // The variants other than `paper` fit each chain to its start and say what each aimed at.
        if !p.last_targets().is_empty() {
            targets = p.last_targets().to_vec();
        }
        for (i, crate::teach::Attempt { traj, ok }) in attempts.iter().enumerate() {
            let to = match targets.get(i).copied().flatten() {
                Some(g) => match p.subgoals().iter().position(|&s| s == g) {
                    Some(k) => format!("★{}", k + 1),
                    None => app.world().state_label(g),
                },
                None => "goal".into(),
            };
            let mark = if *ok {
                Span::styled("✓", theme().ok)
            } else {
                Span::styled("✗", theme().failed)
            };
            let what = if *ok {
                format!(
                    " to {to}: reached in {}",
                    crate::tui::app::steps(traj.len())
                )
            } else {
                match struggle_of(app.world(), targets.get(i).copied().flatten(), traj) {
                    Struggle::TooCostly { cost, best } => format!(
                        " to {to}: reached at cost {}, best {}",
                        cost_text(cost),
                        cost_text(best)
                    ),
                    Struggle::Stuck { at, steps } => format!(
                        " to {to}: stuck at {} after {}",
                        app.world().state_label(at),
                        crate::tui::app::steps(steps)
                    ),
                    // `struggle_of` judges a trajectory alone, never `Unsure`.
                    Struggle::Unsure { .. } => format!(" to {to}: unsure"),
                }
            };
            lines.push(Line::from(vec![mark, Span::raw(what)]));
        }
    }
    lines
}

/// Write `label` centred over the gauge in `area` (filled to `ratio` in `style`), each character
/// in the colour that contrasts with the part of the bar under it: over the fill the fill's
/// colour is its background, so the label is never the fill's colour on the fill.
fn gauge_label(area: Rect, buf: &mut Buffer, label: &str, ratio: f64, style: Style) {
    let n = label.chars().count().min(usize::from(area.width)) as u16;
    let x0 = area.left() + (area.width - n) / 2;
    let end = area.left() + (f64::from(area.width) * ratio).floor() as u16;
    let fill = style.fg.unwrap_or(Color::Reset);
    let back = style.bg.unwrap_or(Color::Reset);
    let ink = |on: Color| match on {
        Color::Reset => Color::Reset,
        Color::Black | Color::DarkGray | Color::Blue | Color::Red | Color::Magenta => Color::White,
        _ => Color::Black,
    };
    for (i, ch) in label.chars().take(usize::from(n)).enumerate() {
        let x = x0 + i as u16;
        if let Some(cell) = buf.cell_mut((x, area.top())) {
            let filled = x < end;
            let bg = if filled { fill } else { back };
            cell.set_symbol(ch.encode_utf8(&mut [0; 4]));
            cell.set_style(Style::new().fg(ink(bg)).bg(bg).add_modifier(Modifier::BOLD));
            if filled && style.fg.is_none() {
                // Mono: the fill is reversed, so is the label over it.
                cell.modifier.insert(Modifier::REVERSED);
            }
        }
    }
}
