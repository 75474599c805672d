//! The editor's model: the map being edited, the cursor, the brush, the live check, and
//! [`Editor::update`], which turns one [`Event`] into changes and [`Effect`]s without any I/O.

use super::doc::{car_extent, DocWorld, MapDoc, PlaceList, FREE, GOAL, START, WALL};
use super::keys::{action_for, Action};
use super::layout::{follow, layout, Geom};
use crate::tui::app::line_steps;
use crate::tui::event::Event;
use crate::tui::kit::layout::{status_rows, wrap, KEY_BAR_ROWS, STATUS_ROWS};
use crate::world::map_file::TerrainSpec;
use crate::world::map_file::{map_text, parse_map_file, parse_world, read_map_bytes, Place};
use crate::world::{limits, MapError, Pose};
use ratatui::crossterm::event::{
    KeyCode, KeyEvent, KeyEventKind, KeyModifiers, MouseButton, MouseEvent, MouseEventKind,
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
    /// Typing a one-line answer in the status line: the map's name, a new terrain class, a
    /// cost, a size.
    Prompt(Prompt),
}

/// What a one-line prompt asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ask {
    /// The map's name.
    Name,
    /// A new terrain class: `CHAR COST [NAME]`.
    AddClass,
    /// A new cost for terrain class `k`.
    Cost(usize),
    /// The grid's new size: `COLSxROWS`.
    Size,
    /// A new name for terrain class `k`.
    Rename(usize),
    /// The map's one-sentence description.
    Description,
}

/// A one-line prompt: what it asks, the text so far, and why the last Enter was refused.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Prompt {
    /// What it asks for.
    pub ask: Ask,
    /// The text typed so far.
    pub text: String,
    /// The refusal of the last Enter (the text stays, to be fixed).
    pub error: Option<String>,
    /// Whether `text` is the old value, selected: the first character typed replaces it
    /// (Backspace clears it), while Right or End keeps it for editing.
    pub selected: bool,
}

/// The most characters a prompt takes (a class name is at most 64 of them).
const PROMPT_MAX: usize = 100;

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

/// Shown when `c` or `-` is pressed with a brush that is no terrain class.
pub const NO_CLASS_BRUSH: &str =
    "Cannot: the brush is no terrain class; pick one first (3-9 or its character), or add one with +.";

/// The class `CHAR COST [NAME]` typed at the prompt (the name defaults to "terrain CHAR");
/// [`check_classes`] then judges it as the loader would.
pub fn parse_class(text: &str) -> Result<TerrainSpec, String> {
    const HOW: &str = "type CHAR COST [NAME], e.g. `~ 20 river`";
    let text = text.trim();
    let (ch, rest) = text.split_once(char::is_whitespace).unwrap_or((text, ""));
    let mut chars = ch.chars();
    let (Some(c), None) = (chars.next(), chars.next()) else {
        return Err(if ch.is_empty() {
            format!("Nothing typed: {HOW}.")
        } else {
            format!("`{ch}` is not one character: {HOW}.")
        });
    };
    let rest = rest.trim_start();
    let (cost, name) = rest.split_once(char::is_whitespace).unwrap_or((rest, ""));
    if cost.is_empty() {
        return Err(format!("No cost: {HOW}."));
    }
    let cost = parse_cost(cost)?;
    let name = match name.trim() {
        "" => default_class_name(c),
        n => n.to_string(),
    };
    Ok(TerrainSpec {
        char: c,
        name,
        cost: Some(cost),
    })
}

/// The name a class gets when none is typed: "terrain ~".
pub fn default_class_name(c: char) -> String {
    format!("terrain {c}")
}

/// "`~` (name river, cost 20)": how messages name a terrain class.
pub fn class_text(t: &TerrainSpec) -> String {
    format!(
        "`{}` (name {}, cost {})",
        t.char,
        t.name,
        t.cost.unwrap_or(1.0)
    )
}

/// Judge the description `text` with the real loader, on a small map that is otherwise sound:
/// `Err` is the loader's sentence about it.
pub fn check_description(text: &str) -> Result<(), String> {
    let mut probe = MapDoc::new_grid("probe", 3, 1);
    probe.toggle(PlaceList::TestStarts, Place::Cell(0, 1));
    probe.description = text.to_string();
    parse_world(&probe.to_ron(), "description")
        .map(|_| ())
        .map_err(|e| sentence(&e))
}

/// A cost as typed: a number (the loader then says whether it is in range).
fn parse_cost(text: &str) -> Result<f64, String> {
    text.parse::<f64>().map_err(|_| {
        format!(
            "`{text}` is not a number: a cost is a number from {} to {}, e.g. 20.",
            limits::MIN_COST,
            limits::MAX_COST
        )
    })
}

/// Judge the terrain classes `terrain` with the real loader, on a small map that is otherwise
/// sound: `Err` is the loader's sentence about them.
pub fn check_classes(terrain: &[TerrainSpec]) -> Result<(), String> {
    let mut probe = MapDoc::new_grid("probe", 3, 1);
    probe.toggle(PlaceList::TestStarts, Place::Cell(0, 1));
    if let Some(list) = probe.terrain_mut() {
        *list = terrain.to_vec();
    }
    parse_world(&probe.to_ron(), "terrain")
        .map(|_| ())
        .map_err(|e| sentence(&e))
}

/// A size `COLSxROWS` as typed, each side from [`MIN_SIDE`] to the grid limit (as `--size`).
pub fn parse_size(text: &str) -> Result<(usize, usize), String> {
    let (lo, hi) = (MIN_SIDE, limits::MAX_GRID_SIDE);
    let text = text.trim();
    let bad = || format!("`{text}` is not a size; type COLSxROWS, e.g. 16x16 ({lo} to {hi} each).");
    let (c, r) = text.split_once(['x', 'X']).ok_or_else(bad)?;
    let c: usize = c.trim().parse().map_err(|_| bad())?;
    let r: usize = r.trim().parse().map_err(|_| bad())?;
    if ![c, r].iter().all(|v| (lo..=hi).contains(v)) {
        return Err(format!(
            "Size {c}x{r} is out of range: each side must be from {lo} to {hi}."
        ));
    }
    Ok((c, r))
}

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
    /// SHA-256 of the file's bytes when it was opened or last saved (`None`: a new map), to
    /// notice another program's changes before a save overwrites them.
    on_disk: Option<String>,
    /// The next save may overwrite changes made on disk (the person was told and saved again).
    overwrite: bool,
    /// The top-left cell of the window onto a grid larger than the terminal.
    offset: (usize, usize),
    /// The map before each change (a drag stroke is one change), newest last.
    undo: Vec<MapDoc>,
    /// Cells the current paint stroke (a press and its drag) has changed so far.
    stroke: usize,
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
        if let Some(source) = super::disk::broken_link(path) {
            return Err(MapError::Io {
                path: path.display().to_string(),
                source,
            });
        }
        let target = super::disk::target(path);
        if let Some(name) = target.file_name() {
            let dir = target.parent().filter(|d| !d.as_os_str().is_empty());
            crate::store::sweep_orphans(dir.unwrap_or(Path::new(".")), &name.to_string_lossy());
        }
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
        ed.on_disk = Some(crate::store::sha256_hex(&bytes));
        ed.message = if ed.doc.is_parking() {
            format!("Opened {label}. {PARKING_READ_ONLY}")
        } else {
            format!("Opened {label}. ? help")
        };
        let kept = super::disk::recovery_files(&ed.recovery_path());
        if let Some(first) = kept.first() {
            let more = match kept.len() {
                1 => String::new(),
                n => format!(" (and {} more, numbered)", n - 1),
            };
            ed.message = format!(
                "Opened {label}. Unsaved edits of an earlier session are in {}{more}: `hiirl edit` it to look, move it over the map to keep it. ? help",
                first.display()
            );
        }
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
            on_disk: None,
            overwrite: false,
            undo: Vec::new(),
            offset: (0, 0),
            stroke: 0,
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

    /// The text of the status bar's message rows: the message, or under a prompt the prompt's
    /// refusal (the prompt line itself is one row above it).
    pub fn status_text(&self) -> &str {
        match &self.mode {
            Mode::Prompt(p) => p.error.as_deref().unwrap_or(""),
            _ => &self.message,
        }
    }

    /// Rows of the status bar in `area`: what its message needs (a prompt: its line, its
    /// refusal's lines and the key bar), up to a third of the screen.
    pub fn status_rows(&self, area: Rect) -> u16 {
        let most = area.height / 3;
        match self.mode {
            Mode::Prompt(_) => {
                let why = u16::try_from(wrap(self.status_text(), area.width).len()).unwrap_or(1);
                (why.max(1) + 1 + KEY_BAR_ROWS).min(most).max(STATUS_ROWS)
            }
            _ => status_rows(self.status_text(), area.width, most),
        }
    }

    /// Where everything goes at the terminal size last seen (`None`: too small for the map).
    pub fn geometry(&self) -> Option<Geom> {
        self.geometry_in(Rect::new(0, 0, self.size.0, self.size.1))
    }

    /// Where everything goes in `area`.
    pub fn geometry_in(&self, area: Rect) -> Option<Geom> {
        layout(area, &self.doc, self.offset, self.status_rows(area))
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
        let status = self.status_rows(area);
        self.offset = follow(area, &self.doc, self.offset, self.cell, status);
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
                self.after_reshape();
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

    /// The hash of the file's bytes as last read or saved (`None`: a new map).
    pub fn on_disk(&self) -> Option<&str> {
        self.on_disk.as_deref()
    }

    /// The runner saved these bytes' hash.
    pub fn set_on_disk(&mut self, hash: Option<String>) {
        self.on_disk = hash;
    }

    /// Whether this save may overwrite changes on disk; each permission serves one save.
    pub fn take_overwrite(&mut self) -> bool {
        std::mem::take(&mut self.overwrite)
    }

    /// The file changed on disk: the save is refused, and the next Ctrl-S overwrites.
    pub fn changed_on_disk(&mut self) {
        self.after = None;
        self.overwrite = true;
        self.message = format!(
            "Not saved: {} changed on disk since it was opened (another program wrote it). Ctrl-S again overwrites those changes; q then n quits keeping them",
            self.path.display()
        );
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
            Mode::Prompt(p) => return self.prompt_key(k, p),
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
            Action::Paint => {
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
            Action::NextBrush | Action::PrevBrush => {
                let n = 2 + self.doc.terrain().len();
                let step = if action == Action::NextBrush {
                    1
                } else {
                    n - 1
                };
                let next = (usize::from(self.brush) % n + step) % n;
                self.brush = u8::try_from(next).unwrap_or(1);
                self.message = format!("Brush: {}.", self.brush_label());
            }
            Action::Start | Action::Goal => {
                let (which, what) = if action == Action::Start {
                    (START, "start")
                } else {
                    (GOAL, "goal")
                };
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
                    self.message = format!("The {what} is at Cell({r}, {c}).");
                }
            }
            Action::Star => self.toggle(PlaceList::Subgoals),
            Action::TestStart => self.toggle(PlaceList::TestStarts),
            Action::TrainStart => self.toggle(PlaceList::TrainStarts),
            Action::Name => {
                self.open_prompt(Ask::Name, self.doc.name.clone());
                self.message = "Type the name (it replaces the old; → keeps it to edit); Enter sets it, Esc cancels.".into();
            }
            Action::Description => {
                self.open_prompt(Ask::Description, self.doc.description.clone());
                self.message = "Type the description (it replaces the old; → keeps it to edit); Enter sets it, Esc cancels.".into();
            }
            Action::RenameClass => match self.brush_class() {
                Some((k, t)) => {
                    self.open_prompt(Ask::Rename(k), t.name.clone());
                    self.message = format!(
                        "Type the new name of class `{}` (it replaces the old; → keeps it to edit); Enter sets it.",
                        t.char
                    );
                }
                None => self.message = NO_CLASS_BRUSH.into(),
            },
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
            Action::AddClass => {
                self.open_prompt(Ask::AddClass, String::new());
                self.message =
                    "Type CHAR COST [NAME], e.g. `~ 20 river`; Enter adds it, Esc cancels.".into();
            }
            Action::ClassCost => match self.brush_class() {
                Some((k, t)) => {
                    let cost = t.cost.map_or_else(String::new, |c| c.to_string());
                    self.open_prompt(Ask::Cost(k), cost);
                    self.message = format!(
                        "Type the cost of {} (it replaces the old; → keeps it to edit); Enter sets it.",
                        class_text(&t)
                    );
                }
                None => self.message = NO_CLASS_BRUSH.into(),
            },
            Action::RemoveClass => self.remove_class(),
            Action::Resize => {
                let (rows, cols) = self.doc.grid_size();
                self.open_prompt(Ask::Size, format!("{cols}x{rows}"));
                self.message = "Type the size COLSxROWS; Enter resizes, Esc cancels.".into();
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

    /// Open the one-line prompt `ask` with `text` already typed.
    fn open_prompt(&mut self, ask: Ask, text: String) {
        self.mode = Mode::Prompt(Prompt {
            ask,
            selected: !text.is_empty(),
            text,
            error: None,
        });
    }

    /// The brush's terrain class and its index, if the brush is one.
    fn brush_class(&self) -> Option<(usize, TerrainSpec)> {
        let k = usize::from(self.brush.checked_sub(2)?);
        self.doc.terrain().get(k).map(|t| (k, t.clone()))
    }

    /// Keep the brush and the cursor on what the map has after its classes or size changed.
    fn after_reshape(&mut self) {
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

    fn prompt_key(&mut self, k: KeyEvent, mut p: Prompt) {
        match k.code {
            KeyCode::Enter => {
                if let Err(why) = self.answer(p.ask, &p.text) {
                    p.error = Some(why);
                    self.mode = Mode::Prompt(p);
                }
            }
            KeyCode::Esc => {
                self.message = match p.ask {
                    Ask::Name => "Name unchanged.",
                    Ask::AddClass => "No class added.",
                    Ask::Cost(_) => "Cost unchanged.",
                    Ask::Size => "Size unchanged.",
                    Ask::Rename(_) => "Class name unchanged.",
                    Ask::Description => "Description unchanged.",
                }
                .into();
            }
            KeyCode::Right | KeyCode::End | KeyCode::Left | KeyCode::Home => {
                // Keep the old value to edit it (the cursor stays at its end).
                p.selected = false;
                self.mode = Mode::Prompt(p);
            }
            KeyCode::Backspace => {
                if std::mem::take(&mut p.selected) {
                    p.text.clear();
                } else {
                    p.text.pop();
                }
                self.mode = Mode::Prompt(p);
            }
            KeyCode::Char(c) if !c.is_control() && !k.modifiers.contains(KeyModifiers::CONTROL) => {
                // The old value, still selected, gives way to what is typed.
                if std::mem::take(&mut p.selected) {
                    p.text.clear();
                }
                // A name has room to be typed past its limit, so the loader's refusal says so.
                let most = match p.ask {
                    Ask::Name | Ask::Rename(_) => limits::MAX_NAME_CHARS + 1,
                    Ask::Description => limits::MAX_DESCRIPTION_CHARS + 1,
                    _ => PROMPT_MAX,
                };
                if p.text.chars().count() < most {
                    p.text.push(c);
                }
                self.mode = Mode::Prompt(p);
            }
            _ => self.mode = Mode::Prompt(p),
        }
    }

    /// Carry out the prompt's answer `text`, or say why not (the map unchanged).
    fn answer(&mut self, ask: Ask, text: &str) -> Result<(), String> {
        match ask {
            Ask::Name => {
                // Refused here, where it is typed, as the loader would refuse it at load.
                if let Some((_, why)) = limits::hidden_format_in(text) {
                    return Err(format!("The name {why}."));
                }
                if text != self.doc.name {
                    self.doc.name = text.to_string();
                    self.changed();
                }
                self.message = format!("Name: {:?}.", self.doc.name);
            }
            Ask::AddClass => {
                let spec = parse_class(text)?;
                let mut terrain = self.doc.terrain().to_vec();
                terrain.push(spec.clone());
                check_classes(&terrain)?;
                let k = terrain.len() - 1;
                if let Some(list) = self.doc.terrain_mut() {
                    *list = terrain;
                }
                self.brush = u8::try_from(k + 2).unwrap_or(1);
                self.changed();
                let own = KeyEvent::from(KeyCode::Char(spec.char));
                let pick = if k < 7 {
                    format!("key {}", k + 3)
                } else if action_for(&own).is_none() {
                    format!("key {}", spec.char)
                } else {
                    format!("{} is another key's; Tab reaches it", spec.char)
                };
                self.message = format!(
                    "Added terrain class {}; it is the brush ({pick}).",
                    class_text(&spec)
                );
            }
            Ask::Cost(_) if text.trim().is_empty() => self.message = "Cost unchanged.".into(),
            Ask::Cost(k) => {
                let cost = parse_cost(text.trim())?;
                let mut terrain = self.doc.terrain().to_vec();
                let t = terrain
                    .get_mut(k)
                    .ok_or_else(|| "That terrain class is gone.".to_string())?;
                t.cost = Some(cost);
                let label = format!("`{}` ({})", t.char, t.name);
                check_classes(&terrain)?;
                if self.doc.terrain() != terrain.as_slice() {
                    if let Some(list) = self.doc.terrain_mut() {
                        *list = terrain;
                    }
                    self.changed();
                }
                self.message = format!("The cost of {label} is {cost}.");
            }
            Ask::Rename(k) => {
                let mut terrain = self.doc.terrain().to_vec();
                let t = terrain
                    .get_mut(k)
                    .ok_or_else(|| "That terrain class is gone.".to_string())?;
                let name = text.trim();
                if name.is_empty() {
                    return Err(format!(
                        "A class needs a name: type one, e.g. `river` (Esc keeps {:?}).",
                        t.name
                    ));
                }
                t.name = name.to_string();
                let ch = t.char;
                check_classes(&terrain)?;
                if self.doc.terrain() != terrain.as_slice() {
                    if let Some(list) = self.doc.terrain_mut() {
                        *list = terrain;
                    }
                    self.changed();
                }
                self.message = format!("Class `{ch}` is named {name}.");
            }
            Ask::Description => {
                check_description(text)?;
                if text != self.doc.description {
                    self.doc.description = text.to_string();
                    self.changed();
                }
                self.message = format!("Description: {:?}.", self.doc.description);
            }
            Ask::Size => {
                let (cols, rows) = parse_size(text)?;
                let lost = self.doc.cut_off(cols, rows);
                if !lost.is_empty() {
                    let more = match lost.len().saturating_sub(3) {
                        0 => String::new(),
                        n => format!(" and {n} more"),
                    };
                    let them = if lost.len() == 1 { "it" } else { "them" };
                    return Err(format!(
                        "Not resized: {cols}x{rows} would cut off {}{more}; move {them} inside first.",
                        lost[..lost.len().min(3)].join(", ")
                    ));
                }
                // Walls and terrain cut off go without a refusal, but not without a word.
                let (old_rows, old_cols) = self.doc.grid_size();
                let painted = (0..old_rows)
                    .flat_map(|r| (0..old_cols).map(move |c| (r, c)))
                    .filter(|&(r, c)| r >= rows || c >= cols)
                    .filter(|&(r, c)| self.doc.cell(r, c).is_some_and(|x| x != FREE))
                    .count();
                if self.doc.resize(cols, rows) {
                    self.after_reshape();
                    self.changed();
                }
                self.message = match painted {
                    0 => format!("The grid is {cols}x{rows}."),
                    n => format!(
                        "The grid is {cols}x{rows}; {n} painted cell{} cut off (u undoes).",
                        if n == 1 { " was" } else { "s were" }
                    ),
                };
            }
        }
        Ok(())
    }

    /// Remove the brush's terrain class, unless cells use it.
    fn remove_class(&mut self) {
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
        let Some(geom) = self.geometry() else {
            return;
        };
        match m.kind {
            MouseEventKind::Down(MouseButton::Left) => {
                if let Some(cell) = geom.cell_at(m.column, m.row) {
                    self.cell = cell;
                    self.drag = Some(cell);
                    self.stroke = 0;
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_class_is_parsed_as_typed_and_judged_by_the_loader() {
        let t = parse_class(" ~  20   deep river ").expect("parses");
        assert_eq!(
            (t.char, t.name.as_str(), t.cost),
            ('~', "deep river", Some(20.0))
        );
        assert_eq!(parse_class("w 1e-3").expect("parses").name, "terrain w");
        assert!(parse_class("ww 3").is_err());
        assert!(parse_class("~ x").is_err());
        assert!(check_classes(std::slice::from_ref(&t)).is_ok());
        let twin = TerrainSpec {
            name: "other".into(),
            ..t.clone()
        };
        let why = check_classes(&[t, twin]).expect_err("a shared character");
        assert!(why.contains("as terrain class 0 does"), "{why}");
        let many: Vec<TerrainSpec> = (b'a'..=b'z')
            .chain(b'0'..=b'9')
            .map(|c| TerrainSpec {
                char: char::from(c),
                name: format!("t{c}"),
                cost: Some(2.0),
            })
            .collect();
        let why = check_classes(&many).expect_err("36 classes");
        assert!(why.contains("the limit is 32"), "{why}");
    }

    #[test]
    fn a_size_is_cols_by_rows_within_the_grid_limits() {
        assert_eq!(parse_size(" 17x3 "), Ok((17, 3)));
        assert_eq!(parse_size("2X256"), Ok((2, 256)));
        for bad in ["1x3", "3x257", "3", "x", "3x", "-3x4", "3 x 4 x 5"] {
            assert!(parse_size(bad).is_err(), "{bad}");
        }
    }
}
