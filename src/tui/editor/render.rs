//! Drawing the editor: the map (grid cells scaled to fit, or the parking lot in half blocks),
//! the side panel (brush, legend, the live check), the status bar and the overlays, placed by
//! [`super::layout`].

use super::doc::{car_extent, DocWorld, PlaceList, FREE, GOAL, START, WALL};
use super::keys::{help_rows, HELP_WIDTH};
use super::layout::{min_size, raster_size, Geom};
use super::model::{Ask, Check, Editor, Mode};
use crate::tui::kit::dialog::{render_confirm as confirm_dialog, render_key_help, CONFIRM_KEYS};
use crate::tui::kit::pixels::{Canvas, Px};
use crate::tui::kit::status::render_status as kit_status;
use crate::tui::kit::terrain::{cost_text, terrain_color};
use crate::tui::kit::theme::{ink, theme};
use crate::tui::kit::viewport::Picture;
use crate::world::grid::Terrain;
use crate::world::map_file::{ParkingSpec, Place, TerrainSpec};
use crate::world::Pose;
use ratatui::buffer::Buffer;
use ratatui::layout::{HorizontalAlignment, Rect};
use ratatui::style::{Color, Modifier, Style, Stylize};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Paragraph, Widget, Wrap};

/// The theme's colour of a role (its foreground), for the marks drawn as one coloured glyph.
fn role_ink(style: Style) -> Color {
    style.fg.unwrap_or(Color::Reset)
}

/// A grid terrain class as the colour palette reads it.
fn terrain_of(t: &TerrainSpec) -> Terrain {
    Terrain {
        ch: t.char,
        name: t.name.clone(),
        cost: t.cost.unwrap_or(1.0),
    }
}

impl Widget for &Editor {
    fn render(self, area: Rect, buf: &mut Buffer) {
        let Some(geom) = self.geometry_in(area) else {
            render_too_small(self, area, buf);
            if *self.mode() == Mode::ConfirmQuit {
                render_confirm(area, buf);
            }
            return;
        };
        render_title(self, geom.title, buf);
        let title = match geom.view.picture {
            Picture::Grid {
                rows,
                cols,
                r0,
                c0,
                vis_rows,
                vis_cols,
                ..
            } if vis_rows < rows || vis_cols < cols => format!(
                " {} · rows {r0}-{} cols {c0}-{} of {cols}x{rows} ",
                self.doc().name,
                r0 + vis_rows - 1,
                c0 + vis_cols - 1
            ),
            _ => format!(" {} ", self.doc().name),
        };
        Block::bordered()
            .title(Line::from(title))
            .render(geom.map, buf);
        match &self.doc().world {
            DocWorld::Grid { .. } => render_grid(self, &geom, buf),
            DocWorld::Parking(_) => render_parking(self, &geom, buf),
        }
        render_side(self, geom.side, buf);
        render_status(self, geom.status, buf);
        match self.mode() {
            Mode::Help => render_help(self, area, buf),
            Mode::ConfirmQuit => render_confirm(area, buf),
            Mode::Normal | Mode::Prompt(_) => {}
        }
    }
}

fn render_title(ed: &Editor, area: Rect, buf: &mut Buffer) {
    let doc = ed.doc();
    let size = match &doc.world {
        DocWorld::Grid { .. } => {
            let (rows, cols) = doc.grid_size();
            format!("{cols}x{rows} grid")
        }
        DocWorld::Parking(spec) => {
            let (w, h) = raster_size(&spec.raster);
            format!("{w}x{h} parking lot (read-only but for its places)")
        }
    };
    let modified = if ed.dirty() { " · modified" } else { "" };
    Paragraph::new(Line::from(vec![
        Span::styled(" hiirl edit ", Style::new().bold().reversed()),
        Span::raw(format!(" {} · {size}{modified}", ed.path().display())),
    ]))
    .render(area, buf);
}

/// Fill the `cw` x `ch` block at `(x, y)` with `sym` in `style`.
fn fill(buf: &mut Buffer, (x, y): (u16, u16), (cw, ch): (u16, u16), sym: &str, style: Style) {
    for dy in 0..ch {
        for dx in 0..cw {
            if let Some(cell) = buf.cell_mut((x.saturating_add(dx), y.saturating_add(dy))) {
                cell.set_symbol(sym);
                cell.set_style(style);
            }
        }
    }
}

/// Put `sym` at `(x, y)` in `fg`, bold, keeping the background.
fn mark(buf: &mut Buffer, x: u16, y: u16, sym: &str, fg: Color) {
    if let Some(cell) = buf.cell_mut((x, y)) {
        cell.set_symbol(sym);
        cell.set_fg(fg);
        cell.modifier.insert(Modifier::BOLD);
    }
}

fn render_grid(ed: &Editor, geom: &Geom, buf: &mut Buffer) {
    let Picture::Grid {
        cw,
        ch,
        r0,
        c0,
        vis_rows,
        vis_cols,
        ..
    } = geom.view.picture
    else {
        return;
    };
    let doc = ed.doc();
    let palette: Vec<(char, Color)> = doc
        .terrain()
        .iter()
        .enumerate()
        .map(|(k, t)| (t.char, ink(terrain_color(&terrain_of(t), k, false))))
        .collect();
    for r in r0..r0 + vis_rows {
        for c in c0..c0 + vis_cols {
            let Some(at) = geom.view.screen_of_cell(r, c) else {
                continue;
            };
            let (sym, style) = match doc.cell(r, c) {
                Some(WALL) => ("█", Style::new().fg(theme().wall)),
                Some(FREE) | Some(START) => (" ", Style::new()),
                Some(GOAL) => (" ", Style::new().bg(theme().goal)),
                Some(x) => match palette.iter().find(|(c, _)| *c == x) {
                    Some(&(_, bg)) => (" ", Style::new().bg(bg).fg(ink(Color::Gray))),
                    // A character the legend does not know: shown, and the check names it.
                    None => ("?", theme().error),
                },
                None => ("·", Style::new().fg(ink(Color::DarkGray))),
            };
            fill(buf, at, (cw, ch), sym, style);
            let mut marks: Vec<(String, Color)> = Vec::new();
            match doc.cell(r, c) {
                Some(START) => marks.push(("S".into(), role_ink(theme().label))),
                Some(GOAL) => marks.push(("G".into(), theme().on_goal)),
                _ => {}
            }
            let place = Place::Cell(r as u32, c as u32);
            for (list, sym, color) in [
                (PlaceList::Subgoals, "★", role_ink(theme().star)),
                (PlaceList::TestStarts, "◆", role_ink(theme().test_run)),
                (PlaceList::TrainStarts, "●", role_ink(theme().train_start)),
            ] {
                if doc.list(list).contains(&place) {
                    marks.push((sym.into(), color));
                }
            }
            let class = doc
                .cell(r, c)
                .filter(|x| palette.iter().any(|(c, _)| c == x));
            for (i, (sym, color)) in marks.iter().take(usize::from(cw)).enumerate() {
                mark(buf, at.0 + i as u16, at.1, sym, *color);
            }
            // The class's character, quietly, so a terrain reads without colour too.
            if let (Some(x), true) = (class, marks.is_empty()) {
                if let Some(cell) = buf.cell_mut(at) {
                    cell.set_symbol(x.encode_utf8(&mut [0; 4]));
                    cell.modifier.insert(Modifier::DIM);
                }
            }
        }
    }
    grid_cursor(ed, geom, (cw, ch), buf);
}

/// The cursor's cell in the cursor's colour, with a mark that shows without colour.
fn grid_cursor(ed: &Editor, geom: &Geom, (cw, ch): (u16, u16), buf: &mut Buffer) {
    let (r, c) = ed.cursor();
    if let Some((x, y)) = geom.view.screen_of_cell(r, c) {
        for dy in 0..ch {
            for dx in 0..cw {
                if let Some(cell) = buf.cell_mut((x + dx, y + dy)) {
                    cell.set_style(theme().cursor);
                }
            }
        }
        // A mark that shows without colour, in the cell's last column when it is blank.
        if let Some(cell) = buf.cell_mut((x + cw - 1, y)) {
            if cell.symbol() == " " {
                cell.set_symbol("◂");
                cell.set_fg(ink(Color::White));
            }
        }
    }
}

/// The car's rectangle at `pose`, in pixels: (x0, y0, x1, y1) inclusive.
fn car_rect(spec: &ParkingSpec, pose: Pose) -> (i32, i32, i32, i32) {
    let (w, h) = car_extent(spec, pose.heading);
    (pose.x, pose.y, pose.x + w - 1, pose.y + h - 1)
}

fn render_parking(ed: &Editor, geom: &Geom, buf: &mut Buffer) {
    let (Picture::Parking { scale }, DocWorld::Parking(spec)) =
        (geom.view.picture, &ed.doc().world)
    else {
        return;
    };
    let inner = geom.view.inner;
    let (w, h) = (usize::from(inner.width), 2 * usize::from(inner.height));
    let mut cv = Canvas::lot(w, h, scale, &spec.raster);
    cv.rect(car_rect(spec, spec.target), Px::Goal, true);
    cv.rect(car_rect(spec, spec.start), Px::Start, true);
    cv.rect(car_rect(spec, ed.cursor_pose()), Px::Car, true);
    cv.draw(inner, buf);
    let centre = |p: Pose| {
        let (x0, y0, x1, y1) = car_rect(spec, p);
        let (cx, cy) = ((x0 + x1) / 2, (y0 + y1) / 2);
        let (x, y, _) = geom.view.screen_of_pixel(cx as f32, cy as f32)?;
        Some((x, y))
    };
    let arrow = |h: u8| ["→", "↓", "←", "↑"][usize::from(h % 4)];
    let doc = ed.doc();
    for (list, color) in [
        (PlaceList::TrainStarts, role_ink(theme().train_start)),
        (PlaceList::TestStarts, role_ink(theme().test_run)),
        (PlaceList::Subgoals, role_ink(theme().star)),
    ] {
        for place in doc.list(list) {
            if let Place::Pose(p) = *place {
                if let Some((x, y)) = centre(p) {
                    mark(buf, x, y, arrow(p.heading), color);
                }
            }
        }
    }
    if let Some((x, y)) = centre(ed.cursor_pose()) {
        mark(
            buf,
            x,
            y,
            arrow(ed.cursor_pose().heading),
            ink(Color::White),
        );
    }
}

fn render_side(ed: &Editor, area: Rect, buf: &mut Buffer) {
    let doc = ed.doc();
    let dim = Style::new().add_modifier(Modifier::DIM);
    let mut lines: Vec<Line> = Vec::new();
    if doc.is_parking() {
        lines.push(Line::from("Raster read-only; places editable."));
    } else {
        lines.extend(brush_lines(ed));
    }
    lines.push(Line::from(""));
    lines.push(Line::from(vec![
        Span::styled("S", Style::new().bold()),
        Span::raw(" start  "),
        Span::styled("G", Style::new().bold().fg(theme().goal)),
        Span::raw(" goal  "),
        Span::styled("★", theme().star),
        Span::raw(format!(" stars {}", doc.subgoals.len())),
    ]));
    lines.push(Line::from(vec![
        Span::styled("◆", theme().test_run),
        Span::raw(format!(" test starts {}  ", doc.test_starts.len())),
        Span::styled("●", theme().train_start),
        Span::raw(format!(" training {}", doc.train_starts.len())),
    ]));
    let cursor = match &doc.world {
        DocWorld::Grid { .. } => {
            let (r, c) = ed.cursor();
            let here = doc
                .cell(r, c)
                .map_or_else(String::new, |ch| format!(" {ch:?}"));
            format!("Cursor ({r}, {c}){here}")
        }
        DocWorld::Parking(_) => format!("Cursor {}", Place::Pose(ed.cursor_pose()).label()),
    };
    lines.push(Line::styled(cursor, dim));
    lines.push(Line::from(""));
    match ed.check() {
        Check::Loads { states, .. } => lines.push(Line::styled(
            format!("✓ The map loads: {states} states."),
            theme().ok,
        )),
        Check::Refused(why) => {
            lines.push(Line::styled(
                "✗ The map would not load:",
                theme().error.bold(),
            ));
            lines.push(Line::styled(why.clone(), theme().error));
        }
    }
    Paragraph::new(lines)
        .wrap(Wrap { trim: false })
        .block(Block::bordered().title(Line::from(" Map ")))
        .render(area, buf);
}

/// The brush and the list of brushes (wall, free, the terrain classes), the one in use marked.
fn brush_lines(ed: &Editor) -> Vec<Line<'static>> {
    let doc = ed.doc();
    let mut lines = Vec::new();
    lines.push(Line::from(vec![
        Span::raw("Brush: "),
        Span::styled(ed.brush_label(), Style::new().bold()),
    ]));
    let mut brushes = vec![
        ("1".to_string(), "█".to_string(), "wall".to_string(), None),
        (
            "2".to_string(),
            " ".to_string(),
            "free, cost 1".to_string(),
            None,
        ),
    ];
    for (k, t) in doc.terrain().iter().enumerate().take(7) {
        let cost = t.cost.map_or_else(|| "no cost".into(), cost_text);
        brushes.push((
            (k + 3).to_string(),
            t.char.to_string(),
            format!("{}, cost {cost}", t.name),
            Some(ink(terrain_color(&terrain_of(t), k, false))),
        ));
    }
    for (i, (key, sym, what, bg)) in brushes.into_iter().enumerate() {
        let chosen = usize::from(ed.brush()) == i;
        let swatch = match bg {
            Some(bg) => Style::new().bg(bg),
            None if i == 0 => Style::new().fg(theme().wall),
            None => Style::new(),
        };
        let pick = if chosen { "▸" } else { " " };
        lines.push(Line::from(vec![
            Span::raw(format!("{pick}{key} ")),
            Span::styled(format!("{sym}{sym}"), swatch),
            Span::raw(format!(" {what}")),
        ]));
    }
    lines
}

/// What the status line's prompt says before the text typed.
fn prompt_label(ed: &Editor, ask: Ask) -> String {
    match ask {
        Ask::Name => "Name".into(),
        Ask::AddClass => "New terrain class (CHAR COST [NAME])".into(),
        Ask::Cost(k) => match ed.doc().terrain().get(k) {
            Some(t) => format!("Cost of `{}` ({})", t.char, t.name),
            None => "Cost".into(),
        },
        Ask::Size => "Size (COLSxROWS)".into(),
        Ask::Rename(k) => match ed.doc().terrain().get(k) {
            Some(t) => format!("Name of class `{}`", t.char),
            None => "Class name".into(),
        },
        Ask::Description => "Description".into(),
    }
}

/// The keys of a one-line prompt, shown under it until an Enter is refused.
const PROMPT_HINT: &str =
    "type (replaces a selected old value) · → keep it to edit · ⌫ erase · Enter done · Esc cancel";

fn render_status(ed: &Editor, area: Rect, buf: &mut Buffer) {
    let t = theme();
    if let Mode::Prompt(p) = ed.mode() {
        let [prompt, rest] = ratatui::layout::Layout::vertical([
            ratatui::layout::Constraint::Length(1),
            ratatui::layout::Constraint::Min(0),
        ])
        .areas(area);
        // The old value shows selected (reversed) until a key replaces it or → keeps it.
        let bold = Style::new().add_modifier(Modifier::BOLD);
        let text_style = if p.selected { bold.reversed() } else { bold };
        Paragraph::new(Line::from(vec![
            Span::styled(format!("{}: ", prompt_label(ed, p.ask)), bold),
            Span::styled(p.text.clone(), text_style),
            Span::styled("▏", bold),
        ]))
        .render(prompt, buf);
        // A refusal wraps in the rows below the prompt; the prompt's keys stay in the key bar.
        let why = p.error.as_deref().unwrap_or("");
        kit_status(rest, buf, why, t.error, PROMPT_HINT);
        return;
    }
    let msg = ed.message();
    let bad = ["Not saved", "Cannot", "Saving failed", "The parking lot"]
        .iter()
        .any(|p| msg.starts_with(p));
    let style = if bad { t.error } else { t.message };
    let hint = match ed.mode() {
        Mode::Prompt(_) => PROMPT_HINT,
        Mode::Help => "? or Esc closes the help",
        Mode::ConfirmQuit => CONFIRM_KEYS,
        Mode::Normal if ed.doc().is_parking() => {
            "arrows/hjkl move · [ ] turn · click: cursor · * T D places · u undo · ^S save · t teach · ? help · q quit"
        }
        Mode::Normal => {
            "arrows/hjkl move · Space/drag paint · 1-9 brush · S G · * T D places · u undo · ^S save · t teach · ? help · q quit"
        }
    };
    kit_status(area, buf, msg, style, hint);
}

/// The help overlay: the rows of the editor's key table ([`super::keys::KEYS`]).
fn render_help(ed: &Editor, area: Rect, buf: &mut Buffer) {
    let rows: Vec<_> = help_rows().collect();
    let title = " Editor keys (? closes) ";
    render_key_help(area, buf, &rows, title, HELP_WIDTH, ed.help_scroll());
}

fn render_confirm(area: Rect, buf: &mut Buffer) {
    confirm_dialog(area, buf, "The map has unsaved changes. Save them?");
}

fn render_too_small(ed: &Editor, area: Rect, buf: &mut Buffer) {
    let (w, h) = min_size(ed.doc());
    Paragraph::new(vec![
        Line::from("Terminal too small".bold()),
        Line::from(format!(
            "The editor needs at least {w} x {h} for this map; this one is {} x {}.",
            area.width, area.height
        )),
        Line::from("Enlarge the window (or use a smaller font)."),
        Line::from("q quits"),
    ])
    .wrap(Wrap { trim: true })
    .alignment(HorizontalAlignment::Center)
    .render(area, buf);
}
