//! The side and bar panels: title, the task at hand, training progress, the learning curve,
//! the status bar, the help overlay, the quit question and the too-small message.

use super::geometry::min_size;
use crate::tui::app::{App, Screen};
use crate::world::Layout;
use ratatui::buffer::Buffer;
use ratatui::layout::{Constraint, HorizontalAlignment, Layout as Split, Rect};
use ratatui::style::{Color, Modifier, Style, Stylize};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::{
    Axis, Block, Chart, Clear, Dataset, Gauge, GraphType, Paragraph, Widget, Wrap,
};

/// The top line: map, method, round, demonstration steps.
pub fn render_title(app: &App, area: Rect, buf: &mut Buffer) {
    let p = app.protocol();
    let mode = if app.auto() { " · watch mode" } else { "" };
    let line = Line::from(vec![
        Span::styled(" hiirl teach ", Style::new().bold().reversed()),
        Span::raw(format!(
            " {} · {} · round {}/{} · demo steps {}{mode}",
            app.world().name,
            p.method().label(),
            p.round(),
            p.config().rounds,
            p.demo_steps()
        )),
    ]);
    Paragraph::new(line).render(area, buf);
}

/// What the person is asked to do now (or what the agent is doing).
pub fn render_task(app: &App, area: Rect, buf: &mut Buffer) {
    let (title, lines): (&str, Vec<Line>) = match app.screen() {
        Screen::Drawing { request: None } => {
            let steps = app.draft().map_or(0, |d| d.traj.len());
            (
                "Demonstrate",
                vec![
                    Line::from(match (&app.world().layout, app.draft()) {
                        (Layout::Parking(_), _) => {
                            "Drive the car (magenta) into the empty bay (green outline).".into()
                        }
                        (Layout::Grid(_), Some(d)) if d.traj.first() != app.world().mdp.start => {
                            format!(
                                "Draw a full demonstration from {} (@) to the goal G.",
                                app.world().state_label(d.traj.first())
                            )
                        }
                        _ => "Draw a full demonstration from S to the goal G.".to_string(),
                    }),
                    Line::from(format!("Steps so far: {steps}").bold()),
                ],
            )
        }
        Screen::Drawing { request: Some(req) } => {
            let steps = app.draft().map_or(0, |d| d.traj.len());
            let to = match req.to {
                Some(t) => app.place_name(t),
                None => "the goal".into(),
            };
            (
                "The agent needs help",
                vec![
                    Line::from(format!("Steps so far: {steps}").bold()),
                    Line::from(format!("Subtask: {} → {to}", app.place_name(req.from)))
                        .fg(Color::LightRed),
                    Line::from(format!(
                        "It got stuck at {} after {} steps (red path).",
                        app.world().state_label(req.attempt.last()),
                        req.attempt.len()
                    )),
                    Line::from(format!("Draw the piece to {to}; e: let the expert.")),
                ],
            )
        }
        Screen::Marking => (
            "Mark subgoals",
            vec![
                Line::from("Put a star on each critical subgoal"),
                Line::from("(the doors every good path must pass)."),
                Line::from(format!("Stars: {}", app.marks().len()).bold()),
            ],
        ),
        Screen::Training => (
            "Learning",
            vec![Line::from(if app.error().is_some() {
                "Training failed; r retries."
            } else if app.auto() {
                "The agent is learning from the expert's demonstrations."
            } else {
                "The agent is learning from your demonstrations."
            })],
        ),
        Screen::Done => (
            "Finished",
            vec![Line::from(format!(
                "Teaching is done after {} demonstration steps.",
                app.protocol().demo_steps()
            ))],
        ),
    };
    Paragraph::new(lines)
        .wrap(Wrap { trim: true })
        .block(Block::bordered().title(Line::from(format!(" {title} "))))
        .render(area, buf);
}

/// The training panel: a gauge for round and iteration, the loss and lambda, the latest tries.
pub fn render_training(app: &App, area: Rect, buf: &mut Buffer) {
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
    let label = if t.running {
        format!("round {} · iter {}/{}", t.round, t.iter, t.iters.max(1))
    } else {
        format!("{done_rounds}/{rounds} rounds")
    };
    Gauge::default()
        .ratio(ratio)
        .label(label)
        .gauge_style(Style::new().fg(Color::Cyan).bg(Color::DarkGray))
        .render(gauge, buf);
    let fmt = |v: Option<f64>| match v {
        None => "-".to_string(),
        Some(v) if v != 0.0 && v.abs() < 0.01 => format!("{v:.2e}"),
        Some(v) => format!("{v:.3}"),
    };
    let mut lines = vec![Line::from(format!(
        "loss (NLL) {}  lambda {}",
        fmt(t.nll),
        fmt(t.lambda)
    ))];
    if let Some(e) = app.error() {
        lines.push(Line::from(format!("error: {e}")).fg(Color::LightRed));
    } else if t.running {
        lines.push(Line::from("training… (c stops the round early)").fg(Color::Yellow));
    }
    let attempts = p.last_attempts();
    if !attempts.is_empty() {
        lines.push(Line::from("The agent's tries:".bold()));
        // The targets in the protocol's order: the stars after the attempt's start, then the goal.
        let start = attempts[0].0.first();
        let mut targets: Vec<Option<crate::world::StateId>> = p
            .subgoals()
            .iter()
            .filter(|&&g| g != start)
            .map(|&g| Some(g))
            .collect();
        targets.push(None);
        for (i, (traj, ok)) in attempts.iter().enumerate() {
            let to = match targets.get(i).copied().flatten() {
                Some(g) => match p.subgoals().iter().position(|&s| s == g) {
                    Some(k) => format!("★{}", k + 1),
                    None => app.world().state_label(g),
                },
                None => "goal".into(),
            };
            let mark = if *ok {
                Span::styled("✓", Style::new().fg(Color::LightGreen))
            } else {
                Span::styled("✗", Style::new().fg(Color::LightRed))
            };
            let what = if *ok {
                format!(
                    " to {to}: reached in {}",
                    crate::tui::app::steps(traj.len())
                )
            } else {
                format!(
                    " to {to}: stuck at {} after {}",
                    app.world().state_label(traj.last()),
                    crate::tui::app::steps(traj.len())
                )
            };
            lines.push(Line::from(vec![mark, Span::raw(what)]));
        }
    }
    Paragraph::new(lines)
        .wrap(Wrap { trim: true })
        .render(rest, buf);
}

/// The learning curve: demonstration steps against mean test steps, with the oracle line.
pub fn render_chart(app: &App, area: Rect, buf: &mut Buffer) {
    let curve: Vec<(f64, f64)> = app
        .protocol()
        .curve()
        .iter()
        .map(|c| (c.demo_steps as f64, c.eval.mean_steps))
        .collect();
    let x_max = curve.iter().map(|c| c.0).fold(10.0_f64, f64::max) * 1.1;
    let y_max = curve
        .iter()
        .map(|c| c.1)
        .fold(app.oracle() * 2.0, f64::max)
        .max(1.0)
        * 1.1;
    let oracle = [(0.0, app.oracle()), (x_max, app.oracle())];
    let datasets = vec![
        Dataset::default()
            .name("oracle")
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(Color::DarkGray))
            .data(&oracle),
        Dataset::default()
            .name(app.protocol().method().label())
            .marker(Marker::Braille)
            .graph_type(GraphType::Line)
            .style(Style::new().fg(Color::Cyan))
            .data(&curve),
    ];
    Chart::new(datasets)
        .block(Block::bordered().title(Line::from(" Test steps vs demo steps ")))
        .x_axis(
            Axis::default()
                .bounds([0.0, x_max])
                .labels(["0".to_string(), format!("{x_max:.0}")]),
        )
        .y_axis(
            Axis::default()
                .bounds([0.0, y_max])
                .labels(["0".to_string(), format!("{y_max:.0}")]),
        )
        .render(area, buf);
}

/// The keys that matter on the current screen.
pub fn keys_hint(app: &App) -> &'static str {
    if app.confirming_quit() {
        return "y save and quit · n quit without saving · Esc carry on";
    }
    if app.help_open() {
        return "? or Esc closes the help";
    }
    let parking = matches!(app.world().layout, Layout::Parking(_));
    match app.screen() {
        Screen::Drawing { .. } if parking => {
            "↑/w forward ↓/s back ←/a turn left →/d turn right · ⌫ undo · Enter done · e expert · h heat · ? help · q quit"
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
        Screen::Training if app.error().is_some() => "r retry · h heat · p policy · ? help · q quit",
        Screen::Training => "c stop round · Tab skip animation · h heat · p policy · ? help · q quit",
        Screen::Done => "h heat · p policy · ? help · q quit",
    }
}

/// The status bar: the latest message and the keys of this screen.
pub fn render_status(app: &App, area: Rect, buf: &mut Buffer) {
    let msg_style = if app.message().starts_with("Refused") || app.error().is_some() {
        Style::new().fg(Color::LightRed)
    } else {
        Style::new().fg(Color::Yellow)
    };
    let lines = vec![
        Line::from(Span::styled(app.message().to_string(), msg_style)),
        Line::from(Span::styled(
            keys_hint(app),
            Style::new().add_modifier(Modifier::DIM),
        )),
    ];
    Paragraph::new(lines).render(area, buf);
}

/// Every key, for the help overlay.
pub const HELP: &[(&str, &str)] = &[
    ("arrows / WASD", "draw a step (grid: up, down, left, right)"),
    (
        "",
        "parking: ↑ w forward, ↓ s back, ← a turn left, → d turn right",
    ),
    ("mouse drag", "draw across cells (grid); gaps are filled"),
    ("Backspace", "undo the last step"),
    ("Esc", "clear the demonstration being drawn"),
    ("Enter", "give the demonstration / confirm the stars"),
    ("Space / click", "toggle a star at the cursor (marking)"),
    ("e", "let the automated expert answer this request"),
    ("h", "reward heatmap on / off"),
    ("p", "policy arrows (grid) / latest rollout (parking)"),
    ("Tab", "skip the agent's rollout animation"),
    ("c", "stop the training round early"),
    ("r", "retry training after an error"),
    ("?", "this help"),
    ("q", "quit (asks whether to save)"),
    ("Ctrl-C", "quit at once"),
];

/// A rectangle of `w` x `h` centred in `area` (clipped).
pub fn centered(area: Rect, w: u16, h: u16) -> Rect {
    let w = w.min(area.width);
    let h = h.min(area.height);
    Rect::new(
        area.x + (area.width - w) / 2,
        area.y + (area.height - h) / 2,
        w,
        h,
    )
}

/// The help overlay.
pub fn render_help(area: Rect, buf: &mut Buffer) {
    let lines: Vec<Line> = HELP
        .iter()
        .map(|(k, what)| {
            Line::from(vec![
                Span::styled(format!("{k:>14}  "), Style::new().bold().fg(Color::Cyan)),
                Span::raw(*what),
            ])
        })
        .collect();
    let rect = centered(area, 84, HELP.len() as u16 + 2);
    Clear.render(rect, buf);
    Paragraph::new(lines)
        .block(Block::bordered().title(Line::from(" Keys (? closes) ")))
        .render(rect, buf);
}

/// The quit question.
pub fn render_confirm(area: Rect, buf: &mut Buffer) {
    let rect = centered(area, 44, 4);
    Clear.render(rect, buf);
    Paragraph::new(vec![
        Line::from("Save the session before quitting?"),
        Line::from("y yes · n no · Esc carry on".bold()),
    ])
    .alignment(HorizontalAlignment::Center)
    .block(Block::bordered().title(Line::from(" Quit ")))
    .render(rect, buf);
}

/// Shown instead of the picture when the terminal cannot hold the map.
pub fn render_too_small(app: &App, area: Rect, buf: &mut Buffer) {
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
