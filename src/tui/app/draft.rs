//! Drawing a demonstration (keys, mouse drags) and marking the subgoal stars.

use super::keys::Action;
use super::{App, Draft, Mode, Screen};
use crate::teach::protocol::{Answer, Giver, Need};
use crate::tui::kit::viewport::line_steps;
use crate::world::grid::Dir;
use crate::world::parking::{BACK, FORWARD, TURN_CCW, TURN_CW};
use crate::world::{paths, Geometry, StateId, Trajectory, World};
use ratatui::crossterm::event::{MouseButton, MouseEvent, MouseEventKind};
use std::sync::Arc;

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

impl App {
    /// The action a movement key means in this world.
    pub(super) fn move_action(&self, d: Dir) -> usize {
        match self.world.layout {
            Geometry::Grid(_) | Geometry::Table(_) => d.action(),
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
                    let how = match self.world.layout {
                        Geometry::Grid(_) | Geometry::Table(_) => "Space on a cell, or click",
                        // A click on the lot moves the cursor car; Space stars its pose.
                        Geometry::Parking(_) => "drive the cursor car or click, then Space",
                    };
                    self.status.message = format!(
                        "{} Now mark the critical subgoals ({how}), then Enter.",
                        self.status.message
                    );
                    self.marking.cursor = self.world.mdp.start;
                }
            }
            Err(e) => self.status.message = format!("Refused: {e}"),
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
    /// `targets` (the poses at the click; on the draft's target, every pose of that target) by
    /// the automated expert's shortest path, drawn as the draft's next steps (Backspace undoes
    /// them together; any other step or Enter accepts them).
    fn drive_to(&mut self, targets: &[StateId]) {
        let Some(from) = self.drawing.draft.as_ref().map(|d| d.traj.last()) else {
            return;
        };
        if targets.is_empty() {
            self.status.message = "The car is already there.".into();
            return;
        }
        // A click on the bay (or the star) asked for means "park there": the shortest way to
        // any pose that counts as there (the figure `hiirl info` gives), not only to the poses
        // nearest the click, which can take a step or two more.
        let wanted: Vec<StateId> = match &self.drawing.draft {
            Some(d) => d.to.states(&self.world.mdp),
            None => Vec::new(),
        };
        let on_target = wanted.iter().any(|s| targets.contains(s));
        let targets = if on_target { &wanted } else { targets };
        if targets.contains(&from) {
            self.status.message = "The car is already there.".into();
            return;
        }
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

/// "1 step", "5 steps".
pub fn steps(n: usize) -> String {
    if n == 1 {
        "1 step".into()
    } else {
        format!("{n} steps")
    }
}

/// A car pose as a person reads it: "x 30, y 40, facing right" (a grid cell: its label).
pub(crate) fn pose_text(world: &World, s: StateId) -> String {
    match &world.layout {
        Geometry::Parking(p) => match p.poses.get(s as usize) {
            Some(pose) => {
                // Heading h turns h * 90 degrees clockwise on screen from +x.
                let facing = ["right", "down", "left", "up"][usize::from(pose.heading % 4)];
                format!("x {}, y {}, facing {facing}", pose.x, pose.y)
            }
            None => world.state_label(s),
        },
        Geometry::Grid(_) | Geometry::Table(_) => world.state_label(s),
    }
}

/// Why action `a` from `s` is refused, as a status-bar sentence.
pub(super) fn refusal(world: &World, s: StateId, a: usize) -> String {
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
        Geometry::Table(_) => format!("Refused: {} does not move.", world.action_names()[a]),
    }
}
