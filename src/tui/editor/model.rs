//! The editor's model: the map being edited, the cursor, the brush, the live check, and
//! [`Editor::update`], which turns one [`Event`] into changes and [`Effect`]s without any I/O.

use super::doc::{car_extent, DocWorld, MapDoc, PlaceList, FREE, GOAL, START, WALL};
use super::keys::{action_for, Action};
use super::render::{follow, layout};
use crate::tui::app::line_steps;
use crate::tui::event::Event;
use crate::world::map_file::{map_text, parse_map_file, parse_world, read_map_bytes, Place};
use crate::world::{limits, MapError, Pose};
use ratatui::crossterm::event::{
    KeyCode, KeyEvent, KeyEventKind, MouseButton, MouseEvent, MouseEventKind,
};
use ratatui::layout::Rect;
use std::path::{Path, PathBuf};

/// What the editor asks its runner to do (the only way `update` has effects outside the model).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Effect {
    /// Write this text to the map's path atomically, then report with [`Editor::saved`].
    Save(String),
    /// A signal ends the editor with unsaved changes: keep this text in [`Editor::recovery_path`].
    Recover(String),
}

/// How the editor ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EditOutcome {
    /// The person quit.
    Quit,
    /// The person asked to teach on the map (saved, and it loads).
    Teach(PathBuf),
    /// A signal (SIGTERM, SIGHUP, SIGINT) ended it; unsaved work went to the recovery file.
    Signal(i32),
}

/// The live check of the map as it would be written: the real loader's verdict.
#[derive(Debug, Clone, PartialEq)]
pub enum Check {
    /// The text loads: its state count, and the text itself (what a save writes).
    Loads {
        /// States of the loaded world.
        states: usize,
        /// The map file text that was checked.
        text: String,
    },
    /// The loader refuses it, with its sentence (without the file position).
    Refused(String),
}

/// Which overlay or input the keys go to.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Mode {
    /// Editing.
    Normal,
    /// The help overlay.
    Help,
    /// Quitting with unsaved changes: save first?
    ConfirmQuit,
    /// Typing the map's name (the text so far).
    Name(String),
}

/// What to do once the save under way has worked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum After {
    Quit,
    Teach,
}

/// Shown when a parking map is asked to change what it keeps read-only.
pub const PARKING_READ_ONLY: &str = "The parking lot is read-only here (its raster comes from docs/tools/convert_parking.py): stars and starts can be placed.";

/// How many changes `u` can undo.
pub const UNDO_DEPTH: usize = 200;

/// The smallest side of a new grid.
pub const MIN_SIDE: usize = 2;

/// The map editor.
#[derive(Debug, Clone)]
pub struct Editor {
    path: PathBuf,
    doc: MapDoc,
    check: Check,
    cell: (usize, usize),
    pose: Pose,
    brush: u8,
    mode: Mode,
    dirty: bool,
    message: String,
    size: (u16, u16),
    drag: Option<(usize, usize)>,
    after: Option<After>,
    outcome: Option<EditOutcome>,
    recovered: Option<String>,
    /// The top-left cell of the window onto a grid larger than the terminal.
    offset: (usize, usize),
    /// The map before each change (a drag stroke is one change), newest last.
    undo: Vec<MapDoc>,
}

/// The loader's sentence of `e`, without the path and position (they name a file not yet written).
pub fn sentence(e: &MapError) -> String {
    match e {
        MapError::At { msg, .. } | MapError::Invalid { msg, .. } => msg.clone(),
        MapError::Io { .. } => e.to_string(),
    }
}

/// The name of a new map at `path`: its file stem, printable characters only, within the limit.
fn name_from_path(path: &Path) -> String {
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_default();
    let name: String = stem
        .chars()
        .filter(|c| !c.is_control())
        .take(limits::MAX_NAME_CHARS)
        .collect();
    if name.trim().is_empty() {
        "map".to_string()
    } else {
        name
    }
}

impl Editor {
    /// Open the map at `path`, or a new `cols` x `rows` grid if there is no file there.
    ///
    /// A file that parses but does not load opens (to be fixed; the check says what is wrong);
    /// one that does not parse, or cannot be read, is a [`MapError`].
    pub fn open(path: &Path, (cols, rows): (usize, usize)) -> Result<Editor, MapError> {
        if !path.exists() {
            let (cols, rows) = (
                cols.clamp(MIN_SIDE, limits::MAX_GRID_SIDE),
                rows.clamp(MIN_SIDE, limits::MAX_GRID_SIDE),
            );
            let doc = MapDoc::new_grid(&name_from_path(path), cols, rows);
            let mut ed = Editor::with_doc(path, doc);
            ed.dirty = true;
            ed.message = format!(
                "New {cols}x{rows} map {}: paint it, place S, G and a test start (T), then Ctrl-S. ? help",
                path.display()
            );
            return Ok(ed);
        }
        let label = path.display().to_string();
        let bytes = read_map_bytes(path)?;
        let text = map_text(&bytes, &label)?;
        let file = parse_map_file(text, &label)?;
        let mut ed = Editor::with_doc(path, MapDoc::from_file(file, text));
        ed.message = if ed.doc.is_parking() {
            format!("Opened {label}. {PARKING_READ_ONLY}")
        } else {
            format!("Opened {label}. ? help")
        };
        Ok(ed)
    }

    /// An editor of `doc`, to be saved at `path` (nothing is read or written).
    pub fn with_doc(path: &Path, doc: MapDoc) -> Editor {
        let pose = match &doc.world {
            DocWorld::Parking(spec) => spec.start,
            DocWorld::Grid { .. } => Pose::new(0, 0, 0),
        };
        let mut ed = Editor {
            path: path.to_path_buf(),
            doc,
            check: Check::Refused(String::new()),
            cell: (0, 0),
            pose,
            brush: 0,
            mode: Mode::Normal,
            dirty: false,
            message: String::new(),
            size: (0, 0),
            drag: None,
            after: None,
            outcome: None,
            recovered: None,
            undo: Vec::new(),
            offset: (0, 0),
        };
        ed.recheck();
        ed
    }

    /// The map file being edited.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Where unsaved work goes when a signal ends the editor: the map's path plus `.unsaved`.
    pub fn recovery_path(&self) -> PathBuf {
        let mut p = self.path.clone().into_os_string();
        p.push(".unsaved");
        PathBuf::from(p)
    }

    /// The map being edited.
    pub fn doc(&self) -> &MapDoc {
        &self.doc
    }

    /// The live check.
    pub fn check(&self) -> &Check {
        &self.check
    }

    /// The grid cursor `(row, col)`.
    pub fn cursor(&self) -> (usize, usize) {
        self.cell
    }

    /// The parking cursor's pose.
    pub fn cursor_pose(&self) -> Pose {
        self.pose
    }

    /// The brush: 0 wall, 1 free, 2 + k terrain class k.
    pub fn brush(&self) -> u8 {
        self.brush
    }

    /// The brush's cell character.
    pub fn brush_char(&self) -> char {
        match self.brush {
            0 => WALL,
            1 => FREE,
            k => self
                .doc
                .terrain()
                .get(usize::from(k - 2))
                .map_or(FREE, |t| t.char),
        }
    }

    /// The brush as the person reads it ("wall", "mud (m, cost 4)").
    pub fn brush_label(&self) -> String {
        match self.brush {
            0 => "wall #".to_string(),
            1 => "free .".to_string(),
            k => match self.doc.terrain().get(usize::from(k - 2)) {
                Some(t) => format!("{} {}", t.name, t.char),
                None => "free .".to_string(),
            },
        }
    }

    /// The open overlay or input.
    pub fn mode(&self) -> &Mode {
        &self.mode
    }

    /// Whether there are changes not yet written.
    pub fn dirty(&self) -> bool {
        self.dirty
    }

    /// The latest message.
    pub fn message(&self) -> &str {
        &self.message
    }

    /// The top-left cell of the window onto a grid larger than the terminal.
    pub fn offset(&self) -> (usize, usize) {
        self.offset
    }

    /// The terminal size last seen.
    pub fn size(&self) -> (u16, u16) {
        self.size
    }

    /// How the editor ended, once it has.
    pub fn outcome(&self) -> Option<&EditOutcome> {
        self.outcome.as_ref()
    }

    /// What the runner reported about the recovery file, if one was written.
    pub fn recovered(&self) -> Option<&str> {
        self.recovered.as_deref()
    }

    /// Run the real loader on the text a save would write.
    fn recheck(&mut self) {
        let text = self.doc.to_ron();
        self.check = match parse_world(&text, &self.path.display().to_string()) {
            Ok(world) => Check::Loads {
                states: world.mdp.n_states,
                text,
            },
            Err(e) => Check::Refused(sentence(&e)),
        };
    }

    /// The map changed: mark it and check it again.
    fn changed(&mut self) {
        self.dirty = true;
        self.recheck();
    }

    /// Take one event; return what the runner must do. Nothing happens after the editor ended.
    pub fn update(&mut self, ev: Event) -> Vec<Effect> {
        let mut fx = Vec::new();
        if self.outcome.is_some() {
            return fx;
        }
        // A drag continues the stroke its press began: one undo step for the whole stroke.
        let stroke = matches!(&ev, Event::Mouse(m) if matches!(m.kind, MouseEventKind::Drag(_)));
        let before = (!stroke).then(|| self.doc.clone());
        let depth = self.undo.len();
        match ev {
            Event::Key(k) => self.on_key(k, &mut fx),
            Event::Mouse(m) => self.on_mouse(m),
            Event::Resize(w, h) => self.size = (w, h),
            Event::Signal(sig) => {
                if self.dirty {
                    fx.push(Effect::Recover(self.doc.to_ron()));
                }
                self.outcome = Some(EditOutcome::Signal(sig));
            }
            Event::Tick | Event::Worker(_) => {}
        }
        // The window onto a large grid follows the cursor.
        let area = Rect::new(0, 0, self.size.0, self.size.1);
        self.offset = follow(area, &self.doc, self.offset, self.cell);
        // An undo (the stack shrank) is not itself a change to undo.
        let undone = self.undo.len() < depth;
        if let Some(before) = before.filter(|b| !undone && *b != self.doc) {
            if self.undo.len() == UNDO_DEPTH {
                self.undo.remove(0);
            }
            self.undo.push(before);
        }
        fx
    }

    /// Go back to the map before the last change.
    fn undo(&mut self) {
        match self.undo.pop() {
            Some(doc) => {
                self.doc = doc;
                self.changed();
                self.message = format!("Undone; {} more to undo.", self.undo.len());
            }
            None => self.message = "Nothing to undo.".into(),
        }
    }

    /// The runner's report of a save: on success the map is clean and a waiting quit or teach
    /// goes ahead; on failure the message says why and the editor stays.
    pub fn saved(&mut self, result: Result<(), String>) {
        let after = self.after.take();
        match result {
            Ok(()) => {
                self.dirty = false;
                let states = match &self.check {
                    Check::Loads { states, .. } => *states,
                    Check::Refused(_) => 0,
                };
                self.message = format!("Saved {} ({states} states).", self.path.display());
                self.outcome = match after {
                    Some(After::Quit) => Some(EditOutcome::Quit),
                    Some(After::Teach) => Some(EditOutcome::Teach(self.path.clone())),
                    None => None,
                };
            }
            Err(why) => self.message = format!("Saving failed: {why}"),
        }
    }

    /// The runner's report of the recovery file.
    pub fn set_recovered(&mut self, note: String) {
        self.recovered = Some(note);
    }

    fn on_key(&mut self, k: KeyEvent, fx: &mut Vec<Effect>) {
        if k.kind == KeyEventKind::Release {
            return;
        }
        match std::mem::replace(&mut self.mode, Mode::Normal) {
            Mode::Normal => {}
            Mode::Help => {
                if !matches!(k.code, KeyCode::Char('?' | 'q') | KeyCode::Esc) {
                    self.mode = Mode::Help;
                }
                return;
            }
            Mode::ConfirmQuit => return self.confirm_key(k.code, fx),
            Mode::Name(text) => return self.name_key(k, text),
        }
        let action = action_for(&k).or_else(|| self.class_brush(&k));
        if let Some(action) = action {
            self.act(action, fx);
        }
    }

    /// A terrain class's own character picks it as the brush (when no key uses that character).
    fn class_brush(&self, k: &KeyEvent) -> Option<Action> {
        let KeyCode::Char(c) = k.code else {
            return None;
        };
        let i = self.doc.terrain().iter().position(|t| t.char == c)?;
        u8::try_from(i + 2).ok().map(Action::Brush)
    }

    fn confirm_key(&mut self, code: KeyCode, fx: &mut Vec<Effect>) {
        match code {
            KeyCode::Char('y' | 'Y') => self.save(fx, Some(After::Quit)),
            KeyCode::Char('n' | 'N') => self.outcome = Some(EditOutcome::Quit),
            KeyCode::Esc | KeyCode::Char('c') => self.message = "Carry on.".into(),
            _ => self.mode = Mode::ConfirmQuit,
        }
    }

    fn name_key(&mut self, k: KeyEvent, mut text: String) {
        match k.code {
            KeyCode::Enter => {
                if text != self.doc.name {
                    self.doc.name = text;
                    self.changed();
                }
                self.message = format!("Name: {:?}.", self.doc.name);
            }
            KeyCode::Esc => self.message = "Name unchanged.".into(),
            KeyCode::Backspace => {
                text.pop();
                self.mode = Mode::Name(text);
            }
            KeyCode::Char(c) if !c.is_control() => {
                // Room to type past the limit, so the loader's refusal can say so.
                if text.chars().count() <= limits::MAX_NAME_CHARS {
                    text.push(c);
                }
                self.mode = Mode::Name(text);
            }
            _ => self.mode = Mode::Name(text),
        }
    }

    fn act(&mut self, action: Action, fx: &mut Vec<Effect>) {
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
                self.message = format!("Cursor car: {}.", Place::Pose(self.pose));
            }
            Action::TurnLeft | Action::TurnRight => {}
            Action::Paint | Action::Brush(_) | Action::Start | Action::Goal if parking => {
                self.message = PARKING_READ_ONLY.into();
            }
            Action::Paint => {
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
            Action::Brush(b) => {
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
            Action::Start | Action::Goal => {
                let (which, what) = if action == Action::Start {
                    (START, "start")
                } else {
                    (GOAL, "goal")
                };
                let (r, c) = self.cell;
                if self.doc.cell(r, c) == Some(which) {
                    self.message = format!("The {what} is already here.");
                } else if self.doc.place_marker(which, r, c) {
                    self.changed();
                    self.message = format!("The {what} is at Cell({r}, {c}).");
                }
            }
            Action::Star => self.toggle(PlaceList::Subgoals),
            Action::TestStart => self.toggle(PlaceList::TestStarts),
            Action::TrainStart => self.toggle(PlaceList::TrainStarts),
            Action::Name => {
                self.mode = Mode::Name(self.doc.name.clone());
                self.message = "Type the name; Enter keeps it, Esc cancels.".into();
            }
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
            Action::Undo => self.undo(),
            Action::Help => self.mode = Mode::Help,
            Action::Quit => {
                if self.dirty {
                    self.mode = Mode::ConfirmQuit;
                } else {
                    self.outcome = Some(EditOutcome::Quit);
                }
            }
        }
    }

    /// Ask the runner to write the map, if it loads; `after` goes ahead once it is written.
    fn save(&mut self, fx: &mut Vec<Effect>, after: Option<After>) {
        match &self.check {
            Check::Loads { text, .. } => {
                self.message = format!("Saving {}...", self.path.display());
                self.after = after;
                fx.push(Effect::Save(text.clone()));
            }
            Check::Refused(why) if after == Some(After::Quit) => {
                self.message = format!("Not saved: {why} (q, then n, quits without saving)");
            }
            Check::Refused(why) => {
                self.message = format!("Not saved: {why}");
            }
        }
    }

    /// The place at the cursor.
    fn cursor_place(&self) -> Place {
        if self.doc.is_parking() {
            Place::Pose(self.pose)
        } else {
            Place::Cell(self.cell.0 as u32, self.cell.1 as u32)
        }
    }

    fn toggle(&mut self, which: PlaceList) {
        let place = self.cursor_place();
        let on = self.doc.toggle(which, place);
        self.changed();
        let state = if on { "on" } else { "off" };
        self.message = format!(
            "{} at {place}: {state} ({} in all).",
            which.label(),
            self.doc.list(which).len()
        );
    }

    /// Paint the brush on `cells` (S and G are left alone); how many cells changed.
    fn paint(&mut self, cells: &[(usize, usize)]) -> usize {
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
            self.message = format!(
                "Painted {n} cell{}: {}.",
                if n == 1 { "" } else { "s" },
                self.brush_label()
            );
        }
        n
    }

    /// Move the cursor one cell (grid) or one car step (parking), staying on the map.
    fn step(&mut self, dr: i64, dc: i64) {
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
    fn clamp_pose(&mut self) {
        let DocWorld::Parking(spec) = &self.doc.world else {
            return;
        };
        let (w, h) = car_extent(spec, self.pose.heading);
        let width = spec.raster.first().map_or(0, |r| r.chars().count()) as i32;
        let height = spec.raster.len() as i32;
        self.pose.x = self.pose.x.clamp(0, (width - w).max(0));
        self.pose.y = self.pose.y.clamp(0, (height - h).max(0));
    }

    fn on_mouse(&mut self, m: MouseEvent) {
        if self.mode != Mode::Normal {
            return;
        }
        let area = Rect::new(0, 0, self.size.0, self.size.1);
        let Some(geom) = layout(area, &self.doc, self.offset) else {
            return;
        };
        match m.kind {
            MouseEventKind::Down(MouseButton::Left) => {
                if let Some(cell) = geom.cell_at(m.column, m.row) {
                    self.cell = cell;
                    self.drag = Some(cell);
                    self.paint(&[cell]);
                } else if let (Some((px, py)), DocWorld::Parking(spec)) =
                    (geom.pixel_at(m.column, m.row), &self.doc.world)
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
                    self.message = format!("Cursor car: {}.", Place::Pose(self.pose));
                }
            }
            MouseEventKind::Drag(MouseButton::Left) => {
                let (Some(from), Some(to)) = (self.drag, geom.cell_at(m.column, m.row)) else {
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
