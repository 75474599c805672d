//! Drawing a demonstration (keys, mouse drags) and marking the subgoal stars.

use super::keys::Action;
use super::{App, Draft, Mode, Screen};
use crate::teach::protocol::{Answer, Giver, Need};
use crate::world::grid::Dir;
use crate::world::parking::{BACK, FORWARD, TURN_CCW, TURN_CW};
use crate::world::{paths, Geometry, StateId, Trajectory, World};
use ratatui::crossterm::event::{MouseButton, MouseEvent, MouseEventKind};
use std::sync::Arc;

/// How many rows and columns from the path a star on a grid may be pointed at and still snap
/// to it (the map's `subgoal_tolerance` when that is larger).
pub const SNAP_CELLS: i64 = 1;

/// What the drawing screens keep besides the draft: whether a mouse drag is drawing.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Drawing {
    /// The demonstration being drawn, if any.
    pub draft: Option<Draft>,
    /// Whether the left button is held down on a drawing screen.
    pub dragging: bool,
    /// Steps the last click on the parking lot drove, while they are the draft's last (one
    /// Backspace undoes them together).
    pub drive: Option<usize>,
}

/// The marking screen's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Marking {
    /// The stars marked so far.
    pub marks: Vec<StateId>,
    /// The stars the agent suggests after the first demonstration (drawn dimmed until marked).
    pub suggested: Vec<StateId>,
    /// How many demonstrations `suggested` was made from (0: not made yet).
    pub suggested_for: usize,
    /// The cursor's state (the last free cell it was on, when it rests on a wall).
    pub cursor: StateId,
    /// The grid cell `(row, col)` the cursor rests on when that cell is a wall (no state, so no
    /// star); `None` when it is on `cursor`.
    pub on_wall: Option<(usize, usize)>,
}

impl Marking {
    /// The grid cell the cursor is drawn on: the wall it rests on, or `cursor`'s cell.
    pub fn cursor_cell(&self, g: &crate::world::grid::GridLayout) -> (usize, usize) {
        self.on_wall.unwrap_or_else(|| {
            let (r, c) = g.cell_of(self.cursor);
            (r as usize, c as usize)
        })
    }
}

impl App {
    /// The action a movement key means in this world.
    fn move_action(&self, d: Dir) -> usize {
        match self.world.layout {
            Geometry::Grid(_) => d.action(),
            Geometry::Parking(_) => match d {
                Dir::Up => FORWARD,
                Dir::Down => BACK,
                Dir::Left => TURN_CCW,
                Dir::Right => TURN_CW,
            },
        }
    }

    pub(super) fn drawing_action(&mut self, action: Action) {
        match action {
            Action::Move(d) => {
                self.step_draft(self.move_action(d));
            }
            Action::Undo => self.undo(),
            // Teaching on: Esc on an empty draft goes back to picking the start.
            Action::Clear
                if self.more.is_some()
                    && self
                        .drawing
                        .draft
                        .as_ref()
                        .is_none_or(|d| d.traj.is_empty()) =>
            {
                self.more = Some(super::More::Pick);
                self.drawing.draft = None;
                self.status.message =
                    "Pick another start (arrows or click), then Enter; Esc cancels.".into();
            }
            Action::Clear => {
                if let Some(d) = &mut self.drawing.draft {
                    d.traj = Trajectory::at(d.traj.first());
                    self.status.message = "Demonstration cleared; start again.".into();
                }
            }
            Action::Confirm => self.finish_draft(),
            Action::Expert if self.more.is_some() => {
                // The expert's path from the picked start, given as the person's extra one.
                let Some(from) = self.drawing.draft.as_ref().map(|d| d.traj.first()) else {
                    return;
                };
                let mdp = &self.world.mdp;
                if let Some(path) = paths::shortest_path(mdp, from, &mdp.goals) {
                    let steps = path.len();
                    self.give_extra(path, Giver::Expert, steps);
                }
            }
            Action::Expert => {
                let need = self.protocol.need();
                self.expert_answers(&need);
            }
            _ => {}
        }
    }

    /// Give `traj` as a demonstration nobody asked for; the next round trains on it.
    fn give_extra(&mut self, traj: Trajectory, giver: Giver, steps: usize) {
        match self
            .protocol
            .answer(&self.world, Answer::ExtraDemo(traj, giver))
        {
            Ok(()) => {
                self.more = None;
                self.drawing.draft = None;
                self.status.message = format!(
                    "Thank you: {steps} demonstration steps given unasked; the next round trains on them."
                );
            }
            Err(e) => self.status.message = format!("Refused: {e}"),
        }
    }

    fn undo(&mut self) {
        if let (Some(n), Some(d)) = (self.drawing.drive.take(), &mut self.drawing.draft) {
            if n <= d.traj.len() {
                for _ in 0..n {
                    d.traj.actions.pop();
                    d.traj.states.pop();
                }
                self.status.message = format!("Drive undone; {} drawn.", steps(d.traj.len()));
                return;
            }
        }
        if let Some(d) = &mut self.drawing.draft {
            if d.traj.actions.pop().is_some() {
                d.traj.states.pop();
                self.status.message = format!("Undone; {} drawn.", steps(d.traj.len()));
            } else {
                self.status.message = "Nothing to undo.".into();
            }
        }
    }

    /// Try one step of the draft; a refused move leaves it unchanged and says why.
    fn step_draft(&mut self, a: usize) -> bool {
        let Some(d) = &mut self.drawing.draft else {
            return false;
        };
        self.drawing.drive = None;
        let s = d.traj.last();
        let next = self.world.mdp.step(s, a);
        if next == s {
            self.status.message = refusal(&self.world, s, a);
            return false;
        }
        d.traj.push(&self.world.mdp, a);
        self.status.message = if d.to.reached(&self.world.mdp, next) {
            format!("{}; there: press Enter to give it.", steps(d.traj.len()))
        } else {
            format!("{} drawn.", steps(d.traj.len()))
        };
        true
    }

    fn finish_draft(&mut self) {
        let Some(d) = self.drawing.draft.clone() else {
            return;
        };
        let end = d.traj.last();
        if !d.to.reached(&self.world.mdp, end) {
            self.status.message = format!(
                "Not there yet: the path ends at {}, it must reach {}.",
                self.world.state_label(end),
                d.to.label(|t| self.place_name(t))
            );
            return;
        }
        let steps = d.traj.len();
        if self.more.is_some() {
            return self.give_extra(d.traj, Giver::Person, steps);
        }
        match self
            .protocol
            .answer(&self.world, Answer::Demo(d.traj, Giver::Person))
        {
            Ok(()) => {
                self.drawing.draft = None;
                self.status.message = format!("Thank you: {steps} demonstration steps given.");
                if self.protocol.need() == Need::Subgoals {
                    self.status.message = format!(
                        "{} Now mark the critical subgoals (Space on a cell, or click), then Enter.",
                        self.status.message
                    );
                    self.marking.cursor = self.world.mdp.start;
                }
            }
            Err(e) => self.status.message = format!("Refused: {e}"),
        }
    }

    /// Make the agent's suggestion once the stars are asked for (from the demonstrations so
    /// far), and say how to accept it.
    pub(super) fn suggest_stars(&mut self) {
        let demos = self.protocol.demo_trajs();
        if self.marking.suggested_for == demos.len() {
            return;
        }
        self.marking.suggested_for = demos.len();
        self.marking.suggested = crate::teach::suggest_subgoals(
            &self.world,
            &demos,
            crate::teach::SuggestRule::default(),
        );
        if !self.marking.suggested.is_empty() {
            self.status.message = format!(
                "{} The agent suggests {} (dimmed): g marks them.",
                self.status.message,
                self.marking.suggested.len()
            );
        }
    }

    pub(super) fn marking_action(&mut self, action: Action) {
        match action {
            Action::Star => match self.marking.on_wall {
                Some((r, c)) => {
                    self.status.message =
                        format!("({r}, {c}) is a wall: a star goes on a free cell.");
                }
                None => self.toggle_mark(self.marking.cursor),
            },
            Action::Confirm => {
                let dist = paths::distances_from(&self.world.mdp, self.world.mdp.start);
                let mut goals = self.marking.marks.clone();
                goals.sort_by_key(|&s| dist.get(s as usize).copied().unwrap_or(u32::MAX));
                let n = goals.len();
                match self.protocol.answer(&self.world, Answer::Subgoals(goals)) {
                    Ok(()) => {
                        self.marking.marks.clear();
                        self.marking.suggested.clear();
                        self.status.message = format!("{n} subgoals given; training starts.");
                    }
                    Err(e) => self.status.message = format!("Refused: {e}"),
                }
            }
            Action::Expert => {
                self.marking.marks = self.world.subgoals.clone();
                self.status.message =
                    "The map's critical subgoals are marked; Enter confirms.".into();
            }
            Action::AcceptSuggested => {
                let new: Vec<StateId> = (self.marking.suggested.iter())
                    .filter(|s| !self.marking.marks.contains(s))
                    .copied()
                    .collect();
                self.status.message = match new.len() {
                    0 if self.marking.suggested.is_empty() => {
                        "The agent has no star to suggest on this demonstration: Space marks one, e the map's.".into()
                    }
                    0 => "The suggested subgoals are all marked already; Enter confirms.".into(),
                    1 => "1 suggested subgoal marked; Space removes it, Enter confirms.".into(),
                    n => {
                        format!("{n} suggested subgoals marked; Space removes one, Enter confirms.")
                    }
                };
                self.marking.marks.extend(new);
            }
            Action::Move(d) => self.move_cursor(d),
            _ => {}
        }
    }

    pub(super) fn move_cursor(&mut self, d: Dir) {
        let cursor = self.marking.cursor;
        match &self.world.layout {
            Geometry::Grid(g) => {
                // The cursor is not the agent: it moves one cell per key, onto walls too (where
                // it marks nothing), so it lands where the person counted.
                let (r0, c0) = self.marking.cursor_cell(g);
                let (r, c) = d.from_cell((r0 as u32, c0 as u32));
                if r < 0 || c < 0 || r >= g.rows as i64 || c >= g.cols as i64 {
                    self.status.message = "The cursor is at the edge of the map.".into();
                    return;
                }
                let (r, c) = (r as usize, c as usize);
                match g.state_at_cell(r, c) {
                    Some(s) => {
                        self.marking.cursor = s;
                        self.marking.on_wall = None;
                        self.status.message = format!("Cursor at {}.", self.world.state_label(s));
                    }
                    None => {
                        self.marking.on_wall = Some((r, c));
                        self.status.message =
                            format!("({r}, {c}) is a wall: stars go on free cells.");
                    }
                }
            }
            Geometry::Parking(_) => {
                let a = self.move_action(d);
                let next = self.world.mdp.step(cursor, a);
                if next == cursor {
                    self.status.message = refusal(&self.world, cursor, a);
                } else {
                    self.marking.cursor = next;
                    self.status.message =
                        format!("Cursor car at {}.", pose_text(&self.world, next));
                }
            }
        }
    }

    /// Space or a click on `pointed` while marking: a star already there is removed; otherwise
    /// the star goes to the nearest state of the demonstrations ([`App::snap_star`]), and the
    /// status line says where when that is not where the person pointed. A star that is already
    /// there is removed (Space toggles), and a point with no demonstration state near it is
    /// refused with the reason. The cursor follows the star.
    fn toggle_mark(&mut self, pointed: StateId) {
        if let Some(i) = self.marking.marks.iter().position(|&m| m == pointed) {
            self.marking.marks.remove(i);
            self.status.message = format!("Star removed at {}.", self.world.state_label(pointed));
            return;
        }
        let s = match self.snap_star(pointed) {
            Ok(s) => s,
            Err(why) => {
                self.status.message = why;
                return;
            }
        };
        self.marking.cursor = s;
        let label = self.world.state_label(s);
        let what = match self.world.layout {
            Geometry::Grid(_) => "cell",
            Geometry::Parking(_) => "pose",
        };
        let marks = &mut self.marking.marks;
        if let Some(i) = marks.iter().position(|&m| m == s) {
            marks.remove(i);
            self.status.message = format!(
                "Star removed at {label}, the nearest {what} of your path ({} marked).",
                marks.len()
            );
        } else if s == pointed {
            marks.push(s);
            self.status.message = format!("Star at {label} ({} marked).", marks.len());
        } else {
            marks.push(s);
            self.status.message = format!(
                "Star {} moved to {label}, the nearest {what} of your path ({} marked).",
                marks.len(),
                marks.len()
            );
        }
    }

    /// Where a star pointed at `pointed` goes: the nearest state of the demonstrations given so
    /// far (the first on the path among equals), because a star is a state the demonstration
    /// passes. On a grid, the nearest path cell (Manhattan) at most [`SNAP_CELLS`] rows and
    /// columns away, or the map's `subgoal_tolerance` if that is larger. On the parking lot, the
    /// path pose whose car centre is nearest the pointed pose's (one with the pointed heading
    /// first, then any heading), at most the map's subgoal tolerance in px away (the lot's `tolerance` unless `subgoal_tolerance` sets
    /// it), and never less than one terminal row of the view (`2 * scale` px: a click cannot
    /// point finer). `Err` is the status-line sentence saying why nothing is near.
    pub fn snap_star(&self, pointed: StateId) -> Result<StateId, String> {
        let path: Vec<StateId> = (self.protocol.demos().iter())
            .flat_map(|d| d.traj.states.iter().copied())
            .collect();
        let tolerance = self.world.settings.subgoal_tolerance;
        match &self.world.layout {
            Geometry::Grid(g) => {
                let reach = i64::from(tolerance.unwrap_or(0)).max(SNAP_CELLS);
                let (pr, pc) = g.cell_of(pointed);
                let (pr, pc) = (i64::from(pr), i64::from(pc));
                let best = (path.iter().copied())
                    .filter_map(|s| {
                        let (r, c) = g.cell_of(s);
                        let (dr, dc) = ((i64::from(r) - pr).abs(), (i64::from(c) - pc).abs());
                        (dr.max(dc) <= reach).then_some((dr + dc, s))
                    })
                    .min_by_key(|&(d, _)| d);
                best.map(|(_, s)| s).ok_or_else(|| {
                    format!(
                        "No star at {}: a star is a cell of your demonstration, and none is within {} of it.",
                        self.world.state_label(pointed),
                        if reach == 1 { "1 cell".to_string() } else { format!("{reach} cells") }
                    )
                })
            }
            Geometry::Parking(p) => {
                let Some(at) = p.pose_of(pointed) else {
                    return Err("No star there: that is not a pose of the lot.".into());
                };
                let scale = match self.geometry().map(|g| g.kind) {
                    Some(crate::tui::ui::geometry::ViewKind::Parking { scale, .. }) => scale,
                    _ => 1,
                };
                let lot = u32::try_from(p.tolerance).unwrap_or(0);
                let reach = tolerance.unwrap_or(lot).max(2 * scale as u32) as f32;
                let (ax, ay) = p.center(at);
                let dist = |s: StateId| {
                    p.pose_of(s).map_or(f32::INFINITY, |q| {
                        let (cx, cy) = p.center(q);
                        ((cx - ax).powi(2) + (cy - ay).powi(2)).sqrt()
                    })
                };
                // Within reach, a pose with the pointed car's heading wins (the person drove the
                // cursor car to that heading), the nearest of any heading otherwise.
                let within = (path.iter().copied())
                    .map(|s| (dist(s), s))
                    .filter(|&(d, _)| d <= reach)
                    .min_by(|a, b| {
                        let turned =
                            |s: StateId| p.pose_of(s).map(|q| q.heading) != Some(at.heading);
                        (turned(a.1), a.0)
                            .partial_cmp(&(turned(b.1), b.0))
                            .unwrap_or(std::cmp::Ordering::Equal)
                    });
                if let Some((_, s)) = within {
                    return Ok(s);
                }
                let best = (path.iter().copied())
                    .map(|s| (dist(s), s))
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                match best {
                    Some((d, s)) => Err(format!(
                        "No star at {}: a star is a pose of your path, and the nearest, {}, is {d:.0} px away (at most {reach:.0}).",
                        self.world.state_label(pointed),
                        self.world.state_label(s)
                    )),
                    None => Err("No star there: there is no demonstration to put it on.".into()),
                }
            }
        }
    }

    pub(super) fn on_mouse(&mut self, m: MouseEvent) {
        if self.mode != Mode::Normal {
            return;
        }
        let Some(geom) = self.geometry() else {
            return;
        };
        let cursor = self.marking.cursor;
        if self.watch.auto && matches!(self.screen(), Screen::Drawing { .. } | Screen::Marking) {
            if matches!(m.kind, MouseEventKind::Down(MouseButton::Left)) {
                if let Some(why) = super::watch_refusal(super::keys::Action::Move(Dir::Up)) {
                    self.status.message = why.into();
                }
            }
            return;
        }
        match m.kind {
            MouseEventKind::Down(MouseButton::Left) => {
                let Some(s) = geom.state_at(&self.world, m.column, m.row, cursor) else {
                    return;
                };
                let grid = matches!(self.world.layout, Geometry::Grid(_));
                match self.screen() {
                    Screen::Marking => {
                        self.marking.cursor = s;
                        self.marking.on_wall = None;
                        if grid {
                            self.toggle_mark(s);
                        } else {
                            self.status.message = format!(
                                "Cursor car at {}: Space stars this pose.",
                                pose_text(&self.world, s)
                            );
                        }
                    }
                    Screen::PickStart => self.marking.cursor = s,
                    Screen::Drawing { .. } if grid => {
                        self.drawing.dragging = true;
                        self.drag_to(s);
                    }
                    Screen::Drawing { .. } => {
                        let near = geom.poses_near(&self.world, m.column, m.row);
                        self.drive_to(&near);
                    }
                    _ => {}
                }
            }
            MouseEventKind::Drag(MouseButton::Left) if self.drawing.dragging => {
                if let Some(s) = geom.state_at(&self.world, m.column, m.row, cursor) {
                    self.drag_to(s);
                } else if let Some((r, c)) = geom.cell_at(m.column, m.row) {
                    // Dragged onto a wall: walk towards it to report the refusal.
                    self.drag_to_cell(r, c);
                }
            }
            MouseEventKind::Up(MouseButton::Left) => self.drawing.dragging = false,
            _ => {}
        }
    }

    /// A click on the parking lot: drive the car from the draft's end to the nearest of
    /// `targets` by the automated expert's shortest path, drawn as the draft's next steps
    /// (Backspace undoes them together; any other step or Enter accepts them).
    fn drive_to(&mut self, targets: &[StateId]) {
        let Some(from) = self.drawing.draft.as_ref().map(|d| d.traj.last()) else {
            return;
        };
        if targets.is_empty() || targets.contains(&from) {
            self.status.message = "The car is already there.".into();
            return;
        }
        // A click on the bay (or the star) asked for means "park there": its pose wins.
        let wanted: Vec<StateId> = match &self.drawing.draft {
            Some(d) => {
                d.to.states(&self.world.mdp)
                    .into_iter()
                    .filter(|s| targets.contains(s))
                    .collect()
            }
            None => Vec::new(),
        };
        let targets = if wanted.is_empty() { targets } else { &wanted };
        let Some(path) = paths::shortest_path(&self.world.mdp, from, targets) else {
            self.status.message = format!(
                "Refused: the car cannot get from {} to there.",
                self.world.state_label(from)
            );
            return;
        };
        for &a in &path.actions {
            if !self.step_draft(usize::from(a)) {
                return;
            }
        }
        self.drawing.drive = Some(path.len());
        let total = self.drawing.draft.as_ref().map_or(0, |d| d.traj.len());
        let there = self
            .drawing
            .draft
            .as_ref()
            .is_some_and(|d| d.to.reached(&self.world.mdp, path.last()));
        self.status.message = format!(
            "Drove to {} in {} by the shortest way ({} in all){}; ⌫ undoes the drive.",
            self.world.state_label(path.last()),
            steps(path.len()),
            steps(total),
            if there { "; there: Enter gives it" } else { "" }
        );
    }

    fn drag_to(&mut self, s: StateId) {
        let Geometry::Grid(g) = &self.world.layout else {
            return;
        };
        let (r, c) = g.cell_of(s);
        self.drag_to_cell(r as usize, c as usize);
    }

    /// Extend the draft towards grid cell `(r, c)` along a 4-connected line (filling the gaps of
    /// a fast drag); stepping back onto the previous cell undoes instead.
    fn drag_to_cell(&mut self, r: usize, c: usize) {
        let world = Arc::clone(&self.world);
        let Geometry::Grid(g) = &world.layout else {
            return;
        };
        let Some(d) = &self.drawing.draft else {
            return;
        };
        let (r0, c0) = g.cell_of(d.traj.last());
        for step in line_steps((r0 as i64, c0 as i64), (r as i64, c as i64)) {
            let Some(d) = &self.drawing.draft else {
                return;
            };
            let Some(dir) = Dir::from_offset(step) else {
                return;
            };
            let next = dir.from_cell(g.cell_of(d.traj.last()));
            let prev = d
                .traj
                .states
                .len()
                .checked_sub(2)
                .map(|i| g.cell_of(d.traj.states[i]));
            if prev.is_some_and(|p| (i64::from(p.0), i64::from(p.1)) == next) {
                self.undo();
                continue;
            }
            if !self.step_draft(dir.action()) {
                return;
            }
        }
    }
}

/// The unit steps of a 4-connected line from `a` to `b` (diagonal moves split in two).
pub fn line_steps(a: (i64, i64), b: (i64, i64)) -> Vec<(i64, i64)> {
    let (dr, dc) = (b.0 - a.0, b.1 - a.1);
    let (nr, nc) = (dr.abs(), dc.abs());
    let (sr, sc) = (dr.signum(), dc.signum());
    let mut out = Vec::with_capacity((nr + nc) as usize);
    let (mut ir, mut ic) = (0, 0);
    while ir < nr || ic < nc {
        // Step along the axis that lags behind the straight line from a to b.
        if ic >= nc || (ir < nr && (2 * ir + 1) * nc < (2 * ic + 1) * nr) {
            out.push((sr, 0));
            ir += 1;
        } else {
            out.push((0, sc));
            ic += 1;
        }
    }
    out
}

/// "1 step", "5 steps".
pub fn steps(n: usize) -> String {
    if n == 1 {
        "1 step".into()
    } else {
        format!("{n} steps")
    }
}

/// A car pose as a person reads it: "x 30, y 40, facing right" (a grid cell: its label).
pub fn pose_text(world: &World, s: StateId) -> String {
    match &world.layout {
        Geometry::Parking(p) => match p.poses.get(s as usize) {
            Some(pose) => {
                // Heading h turns h * 90 degrees clockwise on screen from +x.
                let facing = ["right", "down", "left", "up"][usize::from(pose.heading % 4)];
                format!("x {}, y {}, facing {facing}", pose.x, pose.y)
            }
            None => world.state_label(s),
        },
        Geometry::Grid(_) => world.state_label(s),
    }
}

/// Why action `a` from `s` is refused, as a status-bar sentence.
fn refusal(world: &World, s: StateId, a: usize) -> String {
    match &world.layout {
        Geometry::Grid(g) => {
            // Action 0 (stay) is never refused; treat anything else off the table as "right".
            let (tr, tc) = Dir::from_action(a)
                .unwrap_or(Dir::Right)
                .from_cell(g.cell_of(s));
            format!("Refused: ({tr}, {tc}) is a wall.")
        }
        Geometry::Parking(_) => format!(
            "Refused: {} would hit a line, a parked car or the edge of the lot.",
            world.action_names()[a]
        ),
    }
}
