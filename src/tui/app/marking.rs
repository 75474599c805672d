//! Marking the subgoal stars: the cursor, the agent's suggestions, and stars snapped to the
//! demonstration they were meant for.

use super::draft::{pose_text, refusal};
use super::keys::Action;
use super::App;
use crate::teach::effort::StarKind;
use crate::teach::protocol::Answer;
use crate::world::grid::Dir;
use crate::world::{paths, Geometry, StateId};

/// How many rows and columns from the path a star on a grid may be pointed at and still snap
/// to it (the map's `subgoal_tolerance` when that is larger).
pub(crate) const SNAP_CELLS: i64 = 1;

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
            let n = self.marking.suggested.len();
            let (what, them) = if n == 1 {
                ("star", "it")
            } else {
                ("stars", "them")
            };
            self.status.message = format!(
                "{} The agent suggests {n} {what} (☆): g marks {them}.",
                self.status.message
            );
        }
    }

    pub(super) fn marking_action(&mut self, action: Action) {
        match action {
            Action::Star => match self.marking.on_wall {
                Some((r, c)) => {
                    self.status.message =
                        format!("({r}, {c}) is a wall: a star goes on a free cell.");
                    let why = self.status.message.clone();
                    self.note_star(StarKind::Refuse, None, Some(&why));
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
                        self.note_star(StarKind::Confirm, None, None);
                        self.marking.marks.clear();
                        self.marking.suggested.clear();
                        self.status.message = format!("{n} subgoals given; training starts.");
                    }
                    Err(e) => self.status.message = format!("Refused: {e}"),
                }
            }
            Action::Expert => {
                self.marking.marks = self.world.task.subgoals.clone();
                self.note_star(StarKind::Map, None, None);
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
                if !new.is_empty() {
                    self.note_star(StarKind::Suggested, None, None);
                }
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
                let inside = |(r, c): (i64, i64)| {
                    (r >= 0 && c >= 0 && r < g.rows as i64 && c < g.cols as i64)
                        .then_some((r as usize, c as usize))
                };
                let mut next = inside(d.from_cell((r0 as u32, c0 as u32)));
                if self.screen() == super::Screen::PickStart {
                    // A start is a free cell: the cursor jumps over walls to the next one.
                    while let Some((r, c)) = next.filter(|&(r, c)| g.state_at_cell(r, c).is_none())
                    {
                        next = inside(d.from_cell((r as u32, c as u32)));
                    }
                }
                let Some((r, c)) = next else {
                    self.status.message = "The cursor is at the edge of the map.".into();
                    return;
                };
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
            Geometry::Parking(_) | Geometry::Table(_) => {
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
    pub(super) fn toggle_mark(&mut self, pointed: StateId) {
        if let Some(i) = self.marking.marks.iter().position(|&m| m == pointed) {
            self.marking.marks.remove(i);
            self.status.message = format!("Star removed at {}.", self.world.state_label(pointed));
            return self.note_star(StarKind::Unmark, Some(pointed), None);
        }
        let s = match self.snap_star(pointed) {
            Ok(s) => s,
            Err(why) => {
                self.note_star(StarKind::Refuse, Some(pointed), Some(&why));
                self.status.message = why;
                return;
            }
        };
        self.marking.cursor = s;
        let label = self.world.state_label(s);
        let what = match self.world.layout {
            Geometry::Grid(_) => "cell",
            Geometry::Parking(_) => "pose",
            Geometry::Table(_) => "state",
        };
        let kind = match self.marking.marks.contains(&s) {
            true => StarKind::Unmark,
            false if s == pointed => StarKind::Mark,
            false => StarKind::Move,
        };
        self.note_star(kind, Some(s), None);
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
    pub(crate) fn snap_star(&self, pointed: StateId) -> Result<StateId, String> {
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
            Geometry::Table(_) => match path.contains(&pointed) {
                true => Ok(pointed),
                false => Err("No star there: a star is a state of your path.".into()),
            },
            Geometry::Parking(p) => {
                let Some(at) = p.pose_of(pointed) else {
                    return Err("No star there: that is not a pose of the lot.".into());
                };
                let scale = match self.geometry().map(|g| g.kind) {
                    Some(crate::tui::geometry::ViewKind::Parking { scale, .. }) => scale,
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
}
