//! The world view: grid cells as large as the terminal allows (2x1, 4x2, ... characters), or the parking lot in half-block pixels, with
//! walls, start, goal, stars, demonstrations, the agent's attempts and the optional overlays;
//! terrain classes as quiet backgrounds, named with their costs in the bottom border's legend.

use super::heatmap::{heat_color, Normaliser};
use super::shown::{paths_of, stars_of, suggested_of, test_run, PathKind};
use crate::tui::app::{App, Screen};
use crate::tui::geometry::{ViewGeom, ViewKind};
use crate::tui::kit::terrain::terrain_color;
use crate::tui::kit::theme::{ink, theme};
use crate::world::grid::GridLayout;
use crate::world::{Geometry, StateId};
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Widget};

/// The legend's items for the paths on show now, each in the glyph it is drawn with and its
/// colour (given demonstrations, the one being drawn, failed and passed tries, the test
/// rollout); on the parking lot, the glyphs its canvas draws the paths in without colour.
fn path_legend(app: &App) -> Vec<Span<'static>> {
    let mut items: Vec<(&'static str, PathKind)> = Vec::new();
    let grid = matches!(app.world().layout, Geometry::Grid(_));
    if !app.protocol().demos().is_empty() {
        items.push(("given", PathKind::Demo));
    }
    if app.draft().is_some_and(|d| d.traj.len() > 1) {
        items.push(("yours", PathKind::Draft));
    }
    let tries = app.protocol().last_attempts();
    if app.view().anim > 0 && tries.iter().any(|a| !a.ok) {
        items.push(("failed", PathKind::Failed));
    }
    if app.view().anim > 0 && tries.iter().any(|a| a.ok) {
        items.push(("passed", PathKind::Reached));
    }
    if test_run(app).is_some() {
        items.push(("test", PathKind::TestRun));
    }
    let t = theme();
    (items.into_iter())
        .map(|(text, kind)| {
            let (g, style) = match (grid, kind) {
                (true, _) => (kind.grid_glyph(), kind.style(&t)),
                (false, PathKind::Draft) => (kind.lot_glyph(), t.trail),
                (false, _) => (kind.lot_glyph(), kind.style(&t)),
            };
            Span::styled(format!("{g} {text}"), style)
        })
        .collect()
}

/// The legend's items in border space of `room` columns: as many as fit, from the first, each
/// with a space either side (a lone space between them); the line and the items left over.
fn fit_legend(
    mut items: Vec<Span<'static>>,
    room: usize,
) -> (Option<Line<'static>>, Vec<Span<'static>>) {
    // A leading space, then each item and the space after it.
    let mut used = 1;
    let mut n = 0;
    while let Some(item) = items.get(n) {
        used += item.width() + 1;
        if used > room {
            break;
        }
        n += 1;
    }
    let rest = items.split_off(n);
    if items.is_empty() {
        return (None, rest);
    }
    let mut spans = vec![Span::raw(" ")];
    for item in items {
        spans.push(item);
        spans.push(Span::raw(" "));
    }
    (Some(Line::from(spans).right_aligned()), rest)
}

/// Draw the world view (border included) for `app` at `geom`.
pub(crate) fn render_world(app: &App, geom: &ViewGeom, buf: &mut Buffer) {
    let world = app.world();
    let title = if app.view().heatmap && app.learned().reward.as_deref().is_some() {
        format!(" {} · heat ", world.name)
    } else {
        format!(" {} ", world.name)
    };
    let terrain = terrain_legend(app);
    let width = usize::from(geom.panes.world.width);
    let below = terrain.as_ref().map_or(0, Line::width);
    let mut block = Block::bordered();
    if let Some(legend) = terrain {
        block = block.title_bottom(legend);
    }
    // The paths' legend beside the title, what does not fit there in the bottom border beside
    // the terrain's; when even that leaves some out, the legend takes the title's place (the
    // title bar names the map too), and what still does not fit is left out.
    let items = path_legend(app);
    // Two corners and at least two columns of line between a legend and its neighbour.
    let beside = width.saturating_sub(title.chars().count() + 4);
    let below_room = width.saturating_sub(below + 4);
    let (top, rest) = fit_legend(items.clone(), beside);
    let (bottom, rest) = fit_legend(rest, below_room);
    let (top, bottom) = if rest.is_empty() {
        block = block.title(Line::from(title));
        (top, bottom)
    } else {
        let (top, rest) = fit_legend(items, width.saturating_sub(2));
        (top, fit_legend(rest, below_room).0)
    };
    if let Some(line) = top {
        block = block.title(line);
    }
    if let Some(line) = bottom {
        block = block.title_bottom(line);
    }
    block.render(geom.panes.world, buf);
    match (&world.layout, geom.kind) {
        (Geometry::Grid(g), ViewKind::Grid { .. }) => render_grid(app, g, geom, buf),
        (Geometry::Parking(p), ViewKind::Parking { scale, .. }) => {
            super::parking::render_parking(app, p, geom, scale, buf)
        }
        _ => {}
    }
}

/// The legend of a terrain map: a swatch, the name and the entry cost of each class (the
/// person teaching sees the costs, the learners never do); `None` on a plain map.
fn terrain_legend(app: &App) -> Option<Line<'static>> {
    let g = match &app.world().layout {
        Geometry::Grid(g) => g,
        Geometry::Parking(_) => {
            let room = usize::from(app.geometry().map_or(0, |g| g.panes.world.width));
            return Some(parking_legend(room.saturating_sub(4)));
        }
        Geometry::Table(_) => return None,
    };
    if g.terrains.is_empty() {
        return None;
    }
    let tc = app.view().truecolor;
    let mut spans = Vec::new();
    for (k, t) in g.terrains.iter().enumerate() {
        if k > 0 {
            spans.push(Span::raw(" "));
        }
        // The swatch looks like a cell of the class: its colour, or without colour its letter.
        let swatch = if theme().mono {
            Span::styled(
                format!(" {}", t.ch),
                Style::new().add_modifier(Modifier::DIM),
            )
        } else {
            Span::styled("  ", Style::new().bg(terrain_color(t, k, tc)))
        };
        spans.push(swatch);
        spans.push(Span::raw(format!(" {} {}", t.name, t.cost)));
    }
    Some(Line::from(spans))
}

/// The parking lot's legend: each colour (or, without colour, each glyph) and what it is, as
/// many items as `room` columns hold.
fn parking_legend(room: usize) -> Line<'static> {
    let lot = theme().lot;
    let items: [(Color, &str, &str); 5] = [
        (lot.car, "@", "car"),
        (lot.goal, "G", "target bay"),
        (lot.star, "★", "star"),
        (lot.parked, "▒", "parked"),
        (lot.paint, "░", "paint"),
    ];
    let mut spans = Vec::new();
    let mut used = 0;
    for (k, (color, glyph, what)) in items.into_iter().enumerate() {
        used += usize::from(k > 0) + 3 + what.chars().count();
        if used > room {
            break;
        }
        if k > 0 {
            spans.push(Span::raw(" "));
        }
        spans.push(if theme().mono {
            Span::raw(format!(" {glyph}"))
        } else {
            Span::styled("  ", Style::new().bg(color))
        });
        spans.push(Span::raw(format!(" {what}")));
    }
    Line::from(spans)
}

/// Fill every terminal cell of `rect` with `sym` in `style` (a grid cell's background layer).
fn fill(buf: &mut Buffer, rect: Rect, sym: &str, style: Style) {
    for y in rect.top()..rect.bottom() {
        for x in rect.left()..rect.right() {
            if let Some(cell) = buf.cell_mut((x, y)) {
                cell.set_symbol(sym);
                cell.set_style(style);
            }
        }
    }
}

/// Write `sym` at `(x, y)` with the colours `style` has (the others stay).
fn put1(buf: &mut Buffer, x: u16, y: u16, sym: &str, style: Style) {
    if let Some(cell) = buf.cell_mut((x, y)) {
        cell.set_symbol(sym);
        if let Some(fg) = style.fg {
            cell.set_fg(fg);
        }
        if let Some(bg) = style.bg {
            cell.set_bg(bg);
        }
        cell.modifier.insert(style.add_modifier);
    }
}

/// A grid cell's two-character label at `(x, y)`.
fn put2(buf: &mut Buffer, x: u16, y: u16, sym: [&str; 2], style: Style) {
    for (i, s) in sym.iter().enumerate() {
        put1(buf, x + i as u16, y, s, style);
    }
}

/// The background of free cell `s`: its terrain class's colour from `palette` (one colour per
/// class, made once per frame), the terminal's own on plain.
fn terrain_bg(g: &GridLayout, palette: &[Color], s: StateId) -> Color {
    g.terrain
        .get(s as usize)
        .copied()
        .flatten()
        .and_then(|k| palette.get(usize::from(k)).copied())
        .unwrap_or(Color::Reset)
}

fn render_grid(app: &App, g: &GridLayout, geom: &ViewGeom, buf: &mut Buffer) {
    grid_cells(app, g, geom, buf);
    grid_overlays(app, g, geom, buf);
    let agent = grid_paths(app, g, geom, buf);
    grid_stars(app, g, geom, buf);
    grid_labels(app, g, geom, agent, buf);
    if theme().mono && !(app.view().heatmap && app.learned().reward.is_some()) {
        terrain_letters(g, geom, buf);
    }
    grid_cursor(app, g, geom, buf);
}

/// Without colour, each terrain cell shows its class's letter (dimmed) in every second column,
/// in the blanks the marks over it leave: a path's `•m`, the agent's `@m`, a bare ` m`.
fn terrain_letters(g: &GridLayout, geom: &ViewGeom, buf: &mut Buffer) {
    for r in 0..g.rows {
        for c in 0..g.cols {
            let Some(s) = g.state_at_cell(r, c) else {
                continue;
            };
            let class = g.terrain.get(s as usize).copied().flatten();
            let Some(t) = class.and_then(|k| g.terrains.get(usize::from(k))) else {
                continue;
            };
            let mut ch = [0; 4];
            let letter: &str = t.ch.encode_utf8(&mut ch);
            let rect = geom.cell_rect(r, c);
            // Every second column from the one after the cell's label (where a mark's blank is).
            let (lx, _) = geom.screen_of_cell(r, c);
            let first = rect.left() + (lx + 1 - rect.left()) % 2;
            for y in rect.top()..rect.bottom() {
                for x in (first..rect.right()).step_by(2) {
                    if let Some(cell) = buf.cell_mut((x, y)).filter(|c| c.symbol() == " ") {
                        cell.set_symbol(letter);
                        cell.modifier.insert(Modifier::DIM);
                    }
                }
            }
        }
    }
}

/// The cells: walls, the goal, and each free cell's terrain (or the heat map's colour).
fn grid_cells(app: &App, g: &GridLayout, geom: &ViewGeom, buf: &mut Buffer) {
    let world = app.world();
    let mdp = &world.mdp;
    let heat = app
        .learned()
        .reward
        .as_deref()
        .filter(|_| app.view().heatmap)
        .map(|r| (r, Normaliser::new(r)));
    let tc = app.view().truecolor;
    let th = theme();
    let palette: Vec<Color> = g
        .terrains
        .iter()
        .enumerate()
        .map(|(k, t)| ink(terrain_color(t, k, tc)))
        .collect();
    for r in 0..g.rows {
        for c in 0..g.cols {
            let cell = g.state_at_cell(r, c);
            let style = match cell {
                None => Style::new().fg(th.wall).bg(Color::Reset),
                Some(s) if mdp.is_goal(s) => Style::new().bg(th.goal).fg(th.on_goal),
                Some(s) => match &heat {
                    Some((rw, n)) => Style::new().bg(heat_color(
                        n.at(rw.get(s as usize).copied().unwrap_or(0.0)),
                        tc,
                    )),
                    None => Style::new().bg(terrain_bg(g, &palette, s)),
                },
            };
            let sym = if cell.is_none() { "█" } else { " " };
            fill(buf, geom.cell_rect(r, c), sym, style);
        }
    }
}

/// The overlays asked for: the policy's arrows, the test starts.
fn grid_overlays(app: &App, g: &GridLayout, geom: &ViewGeom, buf: &mut Buffer) {
    let world = app.world();
    let mdp = &world.mdp;
    if app.view().policy {
        if let Some(plan) = app.learned().plan.as_ref() {
            for s in 0..mdp.n_states as StateId {
                if mdp.is_goal(s) {
                    continue;
                }
                let (r, c) = g.cell_of(s);
                let (x, y) = geom.screen_of_cell(r as usize, c as usize);
                let arrow = ["·", "↑", "↓", "←", "→"][plan.greedy_action(s)];
                put2(buf, x, y, [arrow, " "], theme().label);
            }
        }
    }
    if app.view().test_starts {
        for &s in &world.task.test_starts {
            let (r, c) = g.cell_of(s);
            let (x, y) = geom.screen_of_cell(r as usize, c as usize);
            put1(buf, x, y, "○", theme().test_start);
        }
    }
}

/// The paths (demonstrations, tries, the draft, a test rollout); where the animated agent is.
fn grid_paths(app: &App, g: &GridLayout, geom: &ViewGeom, buf: &mut Buffer) -> Option<StateId> {
    let paths = paths_of(app);
    let t = theme();
    let run = test_run(app).map(|states| (states, PathKind::TestRun));
    for (states, kind) in paths.list.into_iter().chain(run) {
        for &s in states {
            let (r, c) = g.cell_of(s);
            let (x, y) = geom.screen_of_cell(r as usize, c as usize);
            put2(buf, x, y, [kind.grid_glyph(), " "], kind.style(&t));
        }
    }
    if let Some(&first) = test_run(app).and_then(|t| t.first()) {
        let (r, c) = g.cell_of(first);
        let (x, y) = geom.screen_of_cell(r as usize, c as usize);
        put1(buf, x, y, "T", t.test_run.add_modifier(Modifier::BOLD));
    }
    paths.agent
}

/// The suggested stars (dimmed) and the stars, numbered in path order.
fn grid_stars(app: &App, g: &GridLayout, geom: &ViewGeom, buf: &mut Buffer) {
    let t = theme();
    for s in suggested_of(app) {
        let (r, c) = g.cell_of(s);
        let (x, y) = geom.screen_of_cell(r as usize, c as usize);
        put2(buf, x, y, ["☆", " "], t.suggested);
    }
    for (i, &s) in stars_of(app).iter().enumerate() {
        let (r, c) = g.cell_of(s);
        let (x, y) = geom.screen_of_cell(r as usize, c as usize);
        let n = if i < 9 {
            char::from(b'1' + i as u8).to_string()
        } else {
            " ".into()
        };
        // The whole cell in the star's colour, so that it stands out over a path's dots.
        fill(
            buf,
            geom.cell_rect(r as usize, c as usize),
            " ",
            Style::new().bg(t.star_cell),
        );
        put2(
            buf,
            x,
            y,
            ["★", &n],
            Style::new()
                .fg(t.on_star)
                .bg(t.star_cell)
                .add_modifier(Modifier::BOLD),
        );
    }
}

/// S, G, and the agent's head (the draft's end, or the animated agent).
fn grid_labels(
    app: &App,
    g: &GridLayout,
    geom: &ViewGeom,
    agent: Option<StateId>,
    buf: &mut Buffer,
) {
    let mdp = &app.world().mdp;
    let t = theme();
    let bold = Style::new().fg(t.on_goal).add_modifier(Modifier::BOLD);
    let (r, c) = g.cell_of(mdp.start);
    let (x, y) = geom.screen_of_cell(r as usize, c as usize);
    put2(buf, x, y, ["S", " "], t.label.add_modifier(Modifier::BOLD));
    for &goal in &mdp.goals {
        let (r, c) = g.cell_of(goal);
        let (x, y) = geom.screen_of_cell(r as usize, c as usize);
        put2(buf, x, y, ["G", " "], bold);
    }
    let head = match app.draft() {
        Some(d) => Some((d.traj.last(), t.draft)),
        None => agent.map(|s| (s, t.label)),
    };
    if let Some((s, style)) = head {
        let (r, c) = g.cell_of(s);
        let (x, y) = geom.screen_of_cell(r as usize, c as usize);
        let style = style.add_modifier(Modifier::BOLD);
        if s == mdp.start {
            // Beside the S, not over it: the start stays visible before the first step.
            put1(buf, x + 1, y, "@", style);
        } else {
            put2(buf, x, y, ["@", " "], style);
        }
    }
}

/// The marking cursor's cell, its marks kept readable.
fn grid_cursor(app: &App, g: &GridLayout, geom: &ViewGeom, buf: &mut Buffer) {
    if matches!(app.screen(), Screen::Marking | Screen::PickStart) {
        let (r, c) = app.marking().cursor_cell(g);
        let (x, y) = geom.screen_of_cell(r, c);
        let rect = geom.cell_rect(r, c);
        let t = theme();
        for cy in rect.top()..rect.bottom() {
            for cx in rect.left()..rect.right() {
                if let Some(cell) = buf.cell_mut((cx, cy)) {
                    // The cursor's colour behind, whatever mark is there drawn readable on it.
                    cell.set_style(t.cursor);
                    if cell.symbol() != " " {
                        cell.set_style(t.on_cursor);
                    }
                }
            }
        }
        if let Some(cell) = buf.cell_mut((x + 1, y)) {
            if cell.symbol() == " " {
                cell.set_symbol("◂");
                cell.set_style(t.on_cursor);
            }
        }
    }
}
