//! What the editor's actions do: moving the cursor, painting, the start and goal, the places,
//! the brushes and terrain classes, and the mouse.

use super::prompt::{class_text, Ask};
use super::{
    After, Check, EditEffect, EditOutcome, Editor, Mode, NO_CLASS_BRUSH, PARKING_READ_ONLY,
};
use crate::tui::editor::doc::{car_extent, DocWorld, PlaceList, GOAL, START};
use crate::tui::editor::keys::Action;
use crate::tui::kit::viewport::line_steps;
use crate::world::map_file::{Place, TerrainSpec};
use ratatui::crossterm::event::{MouseButton, MouseEvent, MouseEventKind};

impl Editor {
    pub(super) fn act(&mut self, action: Action, fx: &mut Vec<EditEffect>) {
        let parking = self.doc.is_parking();
        match action {
            Action::Up => self.step(-1, 0),
            Action::Down => self.step(1, 0),
            Action::Left => self.step(0, -1),
            Action::Right => self.step(0, 1),
            Action::TurnLeft | Action::TurnRight if parking => {
                let d = if action == Action::TurnLeft { 3 } else { 1 };
                self.pose.heading = (self.pose.heading + d) % 4;
                self.clamp_pose();
                self.message = format!("Cursor car: {}.", Place::Pose(self.pose).label());
            }
            Action::TurnLeft | Action::TurnRight => {}
            Action::Paint
            | Action::Brush(_)
            | Action::NextBrush
            | Action::PrevBrush
            | Action::Start
            | Action::Goal
            | Action::AddClass
            | Action::ClassCost
            | Action::RenameClass
            | Action::RemoveClass
            | Action::Resize
                if parking =>
            {
                self.message = PARKING_READ_ONLY.into();
            }
            Action::Paint => self.paint_here(),
            Action::Brush(b) => self.pick_brush(b),
            Action::NextBrush => self.cycle_brush(1),
            Action::PrevBrush => self.cycle_brush(-1),
            Action::Start => self.move_marker(START),
            Action::Goal => self.move_marker(GOAL),
            Action::Star => self.toggle(PlaceList::Subgoals),
            Action::TestStart => self.toggle(PlaceList::TestStarts),
            Action::TrainStart => self.toggle(PlaceList::TrainStarts),
            Action::Name
            | Action::Description
            | Action::RenameClass
            | Action::AddClass
            | Action::ClassCost
            | Action::Resize => self.ask(action),
            Action::Save => self.save(fx, None),
            Action::Teach => {
                if let Check::Refused(why) = &self.check {
                    self.message = format!("Cannot teach on this map: {why}");
                } else if self.dirty {
                    self.save(fx, Some(After::Teach));
                } else {
                    self.outcome = Some(EditOutcome::Teach(self.path.clone()));
                }
            }
            Action::RemoveClass => self.remove_class(),
            Action::Undo => self.undo(),
            Action::Help => {
                self.help_scroll = 0;
                self.mode = Mode::Help;
            }
            Action::Quit => {
                if self.dirty {
                    self.mode = Mode::ConfirmQuit;
                } else {
                    self.outcome = Some(EditOutcome::Quit);
                }
            }
        }
    }

    /// Paint the brush on the cursor's cell, or say why nothing changed.
    fn paint_here(&mut self) {
        self.stroke = 0;
        let n = self.paint(&[self.cell]);
        if n == 0 {
            self.message = match self.doc.cell(self.cell.0, self.cell.1) {
                Some(START | GOAL) => {
                    "S and G are not painted over: move them with S and G.".into()
                }
                _ => "Nothing to paint: the cell is already that.".into(),
            };
        }
    }

    /// Brush `b` (0 wall, 1 free, 2.. the terrain classes), if the map has it.
    fn pick_brush(&mut self, b: u8) {
        if usize::from(b) < 2 + self.doc.terrain().len() {
            self.brush = b;
            self.message = format!("Brush: {}.", self.brush_label());
        } else {
            self.message = format!(
                "This map has {} terrain classes; brush {} is not one.",
                self.doc.terrain().len(),
                b + 1
            );
        }
    }

    /// The next (`by` 1) or the previous (`by` -1) brush, round the list.
    fn cycle_brush(&mut self, by: i8) {
        let n = 2 + self.doc.terrain().len();
        let step = if by > 0 { 1 } else { n - 1 };
        let next = (usize::from(self.brush) % n + step) % n;
        self.brush = u8::try_from(next).unwrap_or(1);
        self.message = format!("Brush: {}.", self.brush_label());
    }

    /// Move the start (`which` START) or the goal (GOAL) to the cursor, never onto the other.
    fn move_marker(&mut self, which: char) {
        let what = if which == START { "start" } else { "goal" };
        let (r, c) = self.cell;
        let other = if which == START { GOAL } else { START };
        if self.doc.cell(r, c) == Some(which) {
            self.message = format!("The {what} is already here.");
        } else if self.doc.cell(r, c) == Some(other) {
            let there = if other == START { "start" } else { "goal" };
            self.message = format!(
                "The {there} is here: the {what} cannot go on it (move the {there} first)."
            );
        } else if self.doc.place_marker(which, r, c) {
            self.changed();
            self.message = format!("The {what} is at ({r}, {c}).");
        }
    }

    /// Open the prompt an action asks with, the old value selected.
    fn ask(&mut self, action: Action) {
        const KEEP: &str = "(it replaces the old; → keeps it to edit)";
        match action {
            Action::Name => {
                self.open_prompt(Ask::Name, self.doc.name.clone());
                self.message = format!("Type the name {KEEP}; Enter sets it, Esc cancels.");
            }
            Action::Description => {
                self.open_prompt(Ask::Description, self.doc.description.clone());
                self.message = format!("Type the description {KEEP}; Enter sets it, Esc cancels.");
            }
            Action::RenameClass => match self.brush_class() {
                Some((k, t)) => {
                    self.open_prompt(Ask::Rename(k), t.name.clone());
                    self.message = format!(
                        "Type the new name of class `{}` {KEEP}; Enter sets it.",
                        t.char
                    );
                }
                None => self.message = NO_CLASS_BRUSH.into(),
            },
            Action::AddClass => {
                self.open_prompt(Ask::AddClass, String::new());
                self.message =
                    "Type CHAR COST [NAME], e.g. `~ 20 river`; Enter adds it, Esc cancels.".into();
            }
            Action::ClassCost => match self.brush_class() {
                Some((k, t)) => {
                    let cost = t.cost.map_or_else(String::new, |c| c.to_string());
                    self.open_prompt(Ask::Cost(k), cost);
                    self.message =
                        format!("Type the cost of {} {KEEP}; Enter sets it.", class_text(&t));
                }
                None => self.message = NO_CLASS_BRUSH.into(),
            },
            Action::Resize => {
                let (rows, cols) = self.doc.grid_size();
                self.open_prompt(Ask::Size, format!("{cols}x{rows}"));
                self.message = "Type the size COLSxROWS; Enter resizes, Esc cancels.".into();
            }
            _ => {}
        }
    }

    /// The brush's terrain class and its index, if the brush is one.
    pub(super) fn brush_class(&self) -> Option<(usize, TerrainSpec)> {
        let k = usize::from(self.brush.checked_sub(2)?);
        self.doc.terrain().get(k).map(|t| (k, t.clone()))
    }

    /// Keep the brush and the cursor on what the map has after its classes or size changed.
    pub(super) fn after_reshape(&mut self) {
        self.drag = None;
        if usize::from(self.brush) >= 2 + self.doc.terrain().len() {
            self.brush = 1;
        }
        let (rows, cols) = self.doc.grid_size();
        self.cell = (
            self.cell.0.min(rows.saturating_sub(1)),
            self.cell.1.min(cols.saturating_sub(1)),
        );
    }

    /// Remove the brush's terrain class, unless cells use it.
    pub(super) fn remove_class(&mut self) {
        let Some((k, t)) = self.brush_class() else {
            self.message = NO_CLASS_BRUSH.into();
            return;
        };
        let n = self.doc.count_cells(t.char);
        if n > 0 {
            self.message = format!(
                "Cannot remove class {}: {n} cell{} use{} it; paint {} over first.",
                class_text(&t),
                if n == 1 { "" } else { "s" },
                if n == 1 { "s" } else { "" },
                if n == 1 { "it" } else { "them" },
            );
            return;
        }
        if let Some(list) = self.doc.terrain_mut() {
            list.remove(k);
        }
        self.brush = 1;
        self.changed();
        self.message = format!(
            "Removed terrain class {}; the brush is free.",
            class_text(&t)
        );
    }

    /// The place at the cursor.
    pub(super) fn cursor_place(&self) -> Place {
        if self.doc.is_parking() {
            Place::Pose(self.pose)
        } else {
            Place::Cell(self.cell.0 as u32, self.cell.1 as u32)
        }
    }

    pub(super) fn toggle(&mut self, which: PlaceList) {
        let place = self.cursor_place();
        let on = self.doc.toggle(which, place);
        self.changed();
        let state = if on { "on" } else { "off" };
        self.message = format!(
            "{} at {}: {state} ({} in all).",
            which.label(),
            place.label(),
            self.doc.list(which).len()
        );
    }

    /// Paint the brush on `cells` (S and G are left alone); how many cells changed.
    pub(super) fn paint(&mut self, cells: &[(usize, usize)]) -> usize {
        if self.doc.is_parking() {
            self.message = PARKING_READ_ONLY.into();
            return 0;
        }
        let ch = self.brush_char();
        let mut n = 0;
        for &(r, c) in cells {
            if matches!(self.doc.cell(r, c), Some(START | GOAL)) {
                continue;
            }
            n += usize::from(self.doc.set_cell(r, c, ch));
        }
        if n > 0 {
            self.changed();
            // A drag says what its whole stroke changed, not its last step's.
            self.stroke += n;
            let total = self.stroke;
            self.message = format!(
                "Painted {total} cell{}: {}.",
                if total == 1 { "" } else { "s" },
                self.brush_label()
            );
        }
        n
    }

    /// Move the cursor one cell (grid) or one car step (parking), staying on the map.
    pub(super) fn step(&mut self, dr: i64, dc: i64) {
        match &self.doc.world {
            DocWorld::Grid { .. } => {
                let (rows, cols) = self.doc.grid_size();
                let r = (self.cell.0 as i64 + dr).clamp(0, rows.saturating_sub(1) as i64);
                let c = (self.cell.1 as i64 + dc).clamp(0, cols.saturating_sub(1) as i64);
                self.cell = (r as usize, c as usize);
            }
            DocWorld::Parking(spec) => {
                let step = spec.step.max(1);
                self.pose.x = self.pose.x.saturating_add(step.saturating_mul(dc as i32));
                self.pose.y = self.pose.y.saturating_add(step.saturating_mul(dr as i32));
                self.clamp_pose();
            }
        }
    }

    /// Keep the parking cursor's car inside the raster.
    pub(super) fn clamp_pose(&mut self) {
        let DocWorld::Parking(spec) = &self.doc.world else {
            return;
        };
        let (w, h) = car_extent(spec, self.pose.heading);
        let width = spec.raster.first().map_or(0, |r| r.chars().count()) as i32;
        let height = spec.raster.len() as i32;
        self.pose.x = self.pose.x.clamp(0, (width - w).max(0));
        self.pose.y = self.pose.y.clamp(0, (height - h).max(0));
    }

    pub(super) fn on_mouse(&mut self, m: MouseEvent) {
        if self.mode != Mode::Normal {
            return;
        }
        let Some(geom) = self.geometry() else {
            return;
        };
        match m.kind {
            MouseEventKind::Down(MouseButton::Left) => {
                if let Some(cell) = geom.view.cell_at(m.column, m.row) {
                    self.cell = cell;
                    self.drag = Some(cell);
                    self.stroke = 0;
                    self.paint(&[cell]);
                } else if let (Some((px, py)), DocWorld::Parking(spec)) =
                    (geom.view.pixel_at(m.column, m.row), &self.doc.world)
                {
                    // The car centred on the pixel, on the start's grid of steps.
                    let (w, h) = car_extent(spec, self.pose.heading);
                    let step = spec.step.max(1);
                    let snap = |v: i32, origin: i32| {
                        origin + ((v - origin) as f64 / f64::from(step)).round() as i32 * step
                    };
                    self.pose.x = snap(px - w / 2, spec.start.x);
                    self.pose.y = snap(py - h / 2, spec.start.y);
                    self.clamp_pose();
                    self.message = format!("Cursor car: {}.", Place::Pose(self.pose).label());
                }
            }
            MouseEventKind::Drag(MouseButton::Left) => {
                let (Some(from), Some(to)) = (self.drag, geom.view.cell_at(m.column, m.row)) else {
                    return;
                };
                let mut at = (from.0 as i64, from.1 as i64);
                let mut cells = Vec::new();
                for (dr, dc) in line_steps(at, (to.0 as i64, to.1 as i64)) {
                    at = (at.0 + dr, at.1 + dc);
                    cells.push((at.0 as usize, at.1 as usize));
                }
                self.paint(&cells);
                self.cell = to;
                self.drag = Some(to);
            }
            MouseEventKind::Up(MouseButton::Left) => self.drag = None,
            _ => {}
        }
    }
}
