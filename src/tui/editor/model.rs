//! The editor's model: the map being edited, the cursor, the brush, the live check, and
//! [`Editor::update`], which turns one [`Event`] into changes and [`EditEffect`]s without any I/O.

use super::doc::{DocWorld, MapDoc, FREE, WALL};
use super::keys::{action_for, Action};
use super::layout::{follow, layout, Geom};
use crate::tui::event::Event;
use crate::tui::kit::dialog;
use crate::tui::kit::layout::{status_rows, wrap, KEY_BAR_ROWS, STATUS_ROWS};
use crate::world::map_file::{map_text, parse_map_file, parse_world, read_map_bytes, TerrainSpec};
use crate::world::{limits, MapError, Pose};
use ratatui::crossterm::event::{KeyCode, KeyEvent, KeyEventKind, MouseEventKind};
use ratatui::layout::Rect;
use std::path::{Path, PathBuf};

mod actions;
mod prompt;

pub(crate) use prompt::{default_class_name, name_classes, place_words};
pub use prompt::{parse_size, Ask, Prompt};

/// What the editor asks its runner to do (the only way `update` has effects outside the model;
/// named apart from teach's `app::Effect`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EditEffect {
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

/// What to do once the save under way has worked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum After {
    Quit,
    Teach,
}

/// Shown when a parking map is asked to change what it keeps read-only.
pub const PARKING_READ_ONLY: &str = "The parking lot is read-only here (its raster comes from docs/tools/convert_parking.py): stars and starts can be placed.";

/// How many changes `u` can undo.
pub(crate) const UNDO_DEPTH: usize = 200;

/// The smallest side of a new grid.
pub(crate) const MIN_SIDE: usize = 2;

/// Shown when `c` or `-` is pressed with a brush that is no terrain class.
pub const NO_CLASS_BRUSH: &str =
    "Cannot: the brush is no terrain class; pick one first (3-9 or its character), or add one with +.";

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
    /// The first row of the help shown (it scrolls when the screen cannot hold it).
    help_scroll: u16,
}

/// The loader's sentence of `e`, without the path and position (they name a file not yet
/// written), in the editor's words: each terrain class of `terrain` (the map's list the loader
/// read) by its character and name rather than its place in the file's list, and each place as
/// teach writes it, `(0, 2)` rather than the file's `Cell(0, 2)`.
pub fn sentence(e: &MapError, terrain: &[TerrainSpec]) -> String {
    match e {
        MapError::At { msg, .. } | MapError::Invalid { msg, .. } => {
            place_words(&name_classes(msg, terrain))
        }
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
                "New {cols}x{rows} map {}: paint it, place S, G and a test start (T), then Ctrl-S; press ? for keys.",
                path.display()
            );
            return Ok(ed);
        }
        let label = path.display().to_string();
        let bytes = read_map_bytes(path)?;
        let text = map_text(&bytes, &label)?;
        let file = parse_map_file(text, &label)?;
        let doc = MapDoc::from_file(file, text).map_err(|msg| MapError::Invalid {
            path: label.clone(),
            msg,
        })?;
        let mut ed = Editor::with_doc(path, doc);
        ed.on_disk = Some(crate::store::sha256_hex(&bytes));
        ed.message = if ed.doc.is_parking() {
            format!("Opened {label}. {PARKING_READ_ONLY}")
        } else {
            format!("Opened {label}; press ? for keys.")
        };
        let kept = super::disk::recovery_files(&ed.recovery_path());
        if let Some(first) = kept.first() {
            let more = match kept.len() {
                1 => String::new(),
                n => format!(" (and {} more, numbered)", n - 1),
            };
            ed.message = format!(
                "Opened {label}. Unsaved edits of an earlier session are in {}{more}: `hiirl edit` it to look, move it over the map to keep it; press ? for keys.",
                first.display()
            );
        }
        Ok(ed)
    }

    /// An editor of `doc`, to be saved at `path` (nothing is read or written).
    pub(crate) fn with_doc(path: &Path, doc: MapDoc) -> Editor {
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
            help_scroll: 0,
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
    pub(crate) fn brush_char(&self) -> char {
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
            // A class's name, then its character, unless the name is the default that ends
            // in it ("terrain m", not "terrain m m").
            k => match self.doc.terrain().get(usize::from(k - 2)) {
                Some(t) if t.name == default_class_name(t.char) => t.name.clone(),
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

    /// The first row of the help shown.
    pub(crate) fn help_scroll(&self) -> u16 {
        self.help_scroll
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
    pub(crate) fn status_rows(&self, area: Rect) -> u16 {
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
            Err(e) => Check::Refused(sentence(&e, self.doc.terrain())),
        };
    }

    /// The map changed: mark it and check it again.
    fn changed(&mut self) {
        self.dirty = true;
        self.recheck();
    }

    /// Take one event; return what the runner must do. Nothing happens after the editor ended.
    pub fn update(&mut self, ev: Event) -> Vec<EditEffect> {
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
                    fx.push(EditEffect::Recover(self.doc.to_ron()));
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
    pub(crate) fn on_disk(&self) -> Option<&str> {
        self.on_disk.as_deref()
    }

    /// The runner saved these bytes' hash.
    pub(crate) fn set_on_disk(&mut self, hash: Option<String>) {
        self.on_disk = hash;
    }

    /// Whether this save may overwrite changes on disk; each permission serves one save.
    pub(crate) fn take_overwrite(&mut self) -> bool {
        std::mem::take(&mut self.overwrite)
    }

    /// The file changed on disk: the save is refused, and the next Ctrl-S overwrites.
    pub(crate) fn changed_on_disk(&mut self) {
        self.after = None;
        self.overwrite = true;
        self.message = format!(
            "Not saved: {} changed on disk since it was opened (another program wrote it). Ctrl-S again overwrites those changes; q then n quits keeping them",
            self.path.display()
        );
    }

    /// The runner's report of the recovery file.
    pub(crate) fn set_recovered(&mut self, note: String) {
        self.recovered = Some(note);
    }

    fn on_key(&mut self, k: KeyEvent, fx: &mut Vec<EditEffect>) {
        if k.kind == KeyEventKind::Release {
            return;
        }
        match std::mem::replace(&mut self.mode, Mode::Normal) {
            Mode::Normal => {}
            Mode::Help => {
                let rows: Vec<_> = super::keys::help_rows().collect();
                let area = ratatui::layout::Rect::new(0, 0, self.size.0, self.size.1);
                let max = dialog::key_help_max_scroll(area, &rows, super::keys::HELP_WIDTH);
                if let Some(s) = dialog::scroll_key(k.code, self.help_scroll, max) {
                    self.help_scroll = s;
                }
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

    fn confirm_key(&mut self, code: KeyCode, fx: &mut Vec<EditEffect>) {
        match code {
            KeyCode::Char('y' | 'Y') => self.save(fx, Some(After::Quit)),
            KeyCode::Char('n' | 'N') => self.outcome = Some(EditOutcome::Quit),
            KeyCode::Esc | KeyCode::Char('c') => self.message = "Carry on.".into(),
            _ => self.mode = Mode::ConfirmQuit,
        }
    }

    /// Ask the runner to write the map, if it loads; `after` goes ahead once it is written.
    fn save(&mut self, fx: &mut Vec<EditEffect>, after: Option<After>) {
        match &self.check {
            Check::Loads { text, .. } => {
                self.message = format!("Saving {}...", self.path.display());
                self.after = after;
                fx.push(EditEffect::Save(text.clone()));
            }
            Check::Refused(why) if after == Some(After::Quit) => {
                self.message = format!("Not saved: {why} (q, then n, quits without saving)");
            }
            Check::Refused(why) => {
                self.message = format!("Not saved: {why}");
            }
        }
    }
}
