//! The RON map file format (version 1) and its loading into a validated `World`.
//!
//! A map file names a world (a grid of cells or a parking-lot raster with a car) and the
//! teaching protocol's places: the critical subgoals, the test tasks' starts and the
//! training starts. Loading never panics: every problem becomes a [`MapError`] whose
//! message is one sentence, pointing at `path:line:col` whenever there is a place to point at.
//!
//! ```text
//! (
//!     version: 1,
//!     name: "grid12",
//!     description: "one sentence",
//!     world: Grid(cells: ["#####", "#S.G#", "#####"]),
//!     subgoals: [Cell(1, 2)],
//!     test_starts: [Cell(1, 2)],
//!     train_starts: [],
//! )
//! ```

use super::grid::{self, GridLayout};
use super::parking::{self, CarSpec, ParkingLayout, Pose};
use super::paths::{self, Predecessors, UNREACHED};
use super::{limits, Layout, MapError, Mdp, StateId, World};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::path::Path;

/// The only map format version this build reads.
pub const FORMAT_VERSION: i64 = 1;

/// The legend of grid `cells` rows, as written in error messages.
const GRID_LEGEND: &str = "'#' wall, '.' free, 'S' start, 'G' goal";
/// The legend of parking `raster` rows, as written in error messages.
const RASTER_LEGEND: &str =
    "'.' free asphalt, 'y' centre-line paint, '#' white line or wall, 'C' parked car";

/// A map file as written: the serde image of the RON text, before validation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapFile {
    /// Format version; must be [`FORMAT_VERSION`].
    pub version: i64,
    /// Short name (e.g. `grid12`).
    pub name: String,
    /// One sentence about the map.
    #[serde(default)]
    pub description: String,
    /// The environment itself.
    pub world: WorldSpec,
    /// Critical subgoals, in the order a path from the start meets them.
    #[serde(default)]
    pub subgoals: Vec<Place>,
    /// Start places of the test tasks (non-empty, disjoint from the training starts).
    pub test_starts: Vec<Place>,
    /// Start places for demonstrations; the map's start is always the first one,
    /// whether or not it is listed.
    #[serde(default)]
    pub train_starts: Vec<Place>,
    /// Optional per-map overrides of the teaching and training defaults.
    #[serde(default)]
    pub settings: Settings,
}

/// Per-map overrides of the defaults (`settings: (step_thr: Some(10), gamma: Some(0.99))`);
/// the command line overrides these in turn.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Extra steps beyond `step_min` before the agent struggles.
    pub step_thr: Option<u32>,
    /// Discount factor of the planner.
    pub gamma: Option<f64>,
    /// Adam learning rate.
    pub lr: Option<f64>,
    /// Training iterations per round.
    pub iters: Option<usize>,
    /// IRLFF's initial lambda.
    pub lambda: Option<f64>,
    /// IRLFF's lambda annealing factor.
    pub alpha_lambda: Option<f64>,
    /// IRLFF's lambda floor.
    pub lambda_min: Option<f64>,
}

/// The environment of a map file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum WorldSpec {
    /// A grid world: one string per row, legend `#` wall, `.` free, `S` start, `G` goal.
    Grid {
        /// The rows, top to bottom.
        cells: Vec<String>,
    },
    /// The parking lot: a raster and a car that drives on it.
    Parking {
        /// The car's size.
        car: CarFile,
        /// Pixels moved by one forward or back action.
        step: i32,
        /// The car's start pose.
        start: PoseFile,
        /// The target pose (the empty bay).
        target: PoseFile,
        /// Success tolerance: summed absolute corner differences to the target.
        tolerance: i32,
        /// The raster rows, top to bottom (y grows downward); legend `.` `y` `#` `C`.
        raster: Vec<String>,
    },
}

/// The car's size as written in a map file (`(length: 80, width: 50)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarFile {
    /// Length along the heading, in pixels.
    pub length: i32,
    /// Width across the heading, in pixels.
    pub width: i32,
}

/// A car pose as written in a map file (`(x: 30, y: 30, heading: 0)`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PoseFile {
    /// Leftmost pixel column of the car.
    pub x: i32,
    /// Topmost pixel row of the car.
    pub y: i32,
    /// Heading in quarter turns, 0..4 (0 faces +x).
    pub heading: u8,
}

impl PoseFile {
    fn pose(self) -> Pose {
        Pose {
            x: self.x,
            y: self.y,
            heading: self.heading,
        }
    }
}

/// A place of the teaching protocol: a grid cell `Cell(row, col)` (0-based) or a car pose
/// `Pose(x: .., y: .., heading: ..)`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Place {
    /// A grid cell, `(row, col)`, 0-based.
    Cell(u32, u32),
    /// A car pose.
    Pose {
        /// Leftmost pixel column of the car.
        x: i32,
        /// Topmost pixel row of the car.
        y: i32,
        /// Heading in quarter turns, 0..4.
        heading: u8,
    },
}

impl std::fmt::Display for Place {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Place::Cell(r, c) => write!(f, "Cell({r}, {c})"),
            Place::Pose { x, y, heading } => write!(f, "Pose(x: {x}, y: {y}, heading: {heading})"),
        }
    }
}

fn pose_label(p: Pose) -> String {
    Place::Pose {
        x: p.x,
        y: p.y,
        heading: p.heading,
    }
    .to_string()
}

/// Read and validate the map file at `path`.
///
/// The file may be a regular file or a pipe (`--map <(cat map.ron)`); it is read with a cap of
/// [`limits::MAX_MAP_BYTES`], and a named pipe with no writer gives an error instead of a hang.
/// Directories and devices are refused before anything is read.
pub fn load_world(path: &Path) -> Result<World, MapError> {
    let label = path.display().to_string();
    let bytes = read_capped(path, &label)?;
    parse_world_bytes(&bytes, &label)
}

/// Parse and validate map file bytes: a UTF-8 byte-order mark is skipped and invalid UTF-8 is
/// refused at the `line:col` of its first bad byte.
pub fn parse_world_bytes(bytes: &[u8], path_label: &str) -> Result<World, MapError> {
    let bytes = bytes.strip_prefix(UTF8_BOM.as_bytes()).unwrap_or(bytes);
    match std::str::from_utf8(bytes) {
        Ok(src) => parse_world(src, path_label),
        Err(e) => {
            let good = e.valid_up_to();
            // The prefix before the first bad byte is valid UTF-8 by definition.
            let prefix = std::str::from_utf8(&bytes[..good]).unwrap_or("");
            let (line, col) = line_col(prefix, prefix.len());
            let bad = bytes.get(good).copied().unwrap_or(0);
            Err(MapError::At {
                path: path_label.to_string(),
                line,
                col,
                msg: format!(
                    "the map file is not valid UTF-8: byte 0x{bad:02X} at byte offset {good} starts no character; save the file as UTF-8"
                ),
            })
        }
    }
}

/// The UTF-8 byte-order mark some editors write at the start of a file.
const UTF8_BOM: &str = "\u{feff}";

/// Read at most [`limits::MAX_MAP_BYTES`] of a regular file or a pipe, refusing anything else.
fn read_capped(path: &Path, label: &str) -> Result<Vec<u8>, MapError> {
    use std::io::Read;
    let io = |source| MapError::Io {
        path: label.to_string(),
        source,
    };
    let invalid = |msg: String| MapError::Invalid {
        path: label.to_string(),
        msg,
    };
    let cap = limits::MAX_MAP_BYTES;
    let too_big = || {
        invalid(format!(
            "the map file is larger than the limit of {cap} bytes (4 MiB)"
        ))
    };
    let file = open_without_blocking(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    let pipe = is_pipe(&meta.file_type());
    if !meta.is_file() && !pipe {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "a device or socket"
        };
        return Err(invalid(format!(
            "the map path is {what}, not a map file; give a regular file or a pipe"
        )));
    }
    if meta.is_file() && meta.len() > cap {
        return Err(too_big());
    }
    restore_blocking(&file).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(cap + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > cap {
        return Err(too_big());
    }
    if pipe && bytes.is_empty() {
        return Err(invalid(
            "the map path is a pipe that gave no data (a named pipe that nothing writes to?)"
                .to_string(),
        ));
    }
    Ok(bytes)
}

/// Open for reading without waiting for a writer: opening a named pipe blocks until one
/// appears, unless `O_NONBLOCK` is given.
#[cfg(unix)]
fn open_without_blocking(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
}

#[cfg(not(unix))]
fn open_without_blocking(path: &Path) -> std::io::Result<std::fs::File> {
    std::fs::File::open(path)
}

/// Clear `O_NONBLOCK` again, so reads of a pipe whose writer is slow wait for its data (a pipe
/// with no writer at all reads as end of file).
#[cfg(unix)]
fn restore_blocking(file: &std::fs::File) -> std::io::Result<()> {
    use std::os::fd::AsRawFd;
    let fd = file.as_raw_fd();
    // SAFETY: `fd` is an open descriptor owned by `file` for the whole call; F_GETFL and
    // F_SETFL only read and set its status flags.
    let flags = unsafe { libc::fcntl(fd, libc::F_GETFL) };
    if flags < 0 {
        return Err(std::io::Error::last_os_error());
    }
    // SAFETY: as above.
    if unsafe { libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK) } < 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

#[cfg(not(unix))]
fn restore_blocking(_file: &std::fs::File) -> std::io::Result<()> {
    Ok(())
}

#[cfg(unix)]
fn is_pipe(ft: &std::fs::FileType) -> bool {
    use std::os::unix::fs::FileTypeExt;
    ft.is_fifo()
}

#[cfg(not(unix))]
fn is_pipe(_ft: &std::fs::FileType) -> bool {
    false
}

/// Parse and validate map source text; `path_label` is the path shown in error messages.
///
/// Safe on any input: every problem is a [`MapError`], never a panic. A leading byte-order
/// mark is skipped; CRLF line endings are accepted, and so are CR-only ones (read as LF).
pub fn parse_world(src: &str, path_label: &str) -> Result<World, MapError> {
    if src.len() as u64 > limits::MAX_MAP_BYTES {
        return Err(MapError::Invalid {
            path: path_label.to_string(),
            msg: format!(
                "the map file is larger than the limit of {} bytes (4 MiB)",
                limits::MAX_MAP_BYTES
            ),
        });
    }
    let src = src.strip_prefix(UTF8_BOM).unwrap_or(src);
    // CR-only line endings (classic Mac): read each CR as a line feed, byte for byte, so
    // positions stay right. A map with any LF is left as it is.
    let owned;
    let src = if src.contains('\r') && !src.contains('\n') {
        owned = src.replace('\r', "\n");
        owned.as_str()
    } else {
        src
    };
    let ctx = Ctx {
        path: path_label,
        loc: Locator::new(src),
    };
    let file: MapFile = match ron::Options::default().from_str(src) {
        Ok(file) => file,
        Err(err) => {
            // A newer format may not parse as version 1: report the version if it is not 1.
            if let Some((v, at)) = ctx.loc.version_token() {
                if v != FORMAT_VERSION {
                    return Err(ctx.at(Some(at), version_message(v)));
                }
            }
            let pos = err.span.start;
            return Err(MapError::At {
                path: path_label.to_string(),
                line: pos.line.max(1),
                col: pos.col.max(1),
                msg: format!("cannot parse the map: {}", err.code),
            });
        }
    };
    if file.version != FORMAT_VERSION {
        return Err(ctx.at(ctx.loc.top_value("version"), version_message(file.version)));
    }
    check_text(&ctx, &file)?;
    check_settings(&ctx, &file.settings)?;
    let built = match &file.world {
        WorldSpec::Grid { cells } => build_grid(&ctx, cells)?,
        WorldSpec::Parking {
            car,
            step,
            start,
            target,
            tolerance,
            raster,
        } => build_parking(&ctx, *car, *step, *start, *target, *tolerance, raster)?,
    };
    if built.mdp.n_states > limits::MAX_STATES {
        return Err(ctx.at(
            ctx.loc.top_value("world"),
            format!(
                "the world has {} states; the limit is {}",
                built.mdp.n_states,
                limits::MAX_STATES
            ),
        ));
    }
    let places = resolve_places(&ctx, &file, &built)?;
    Ok(World {
        name: file.name,
        description: file.description,
        mdp: built.mdp,
        layout: built.layout,
        subgoals: places.subgoals,
        test_starts: places.test_starts,
        train_starts: places.train_starts,
        settings: file.settings,
    })
}

/// The `name` and `description`: not empty (name), not too long, and free of control
/// characters, which would reach the terminal (escape sequences) and, for the name, file names.
fn check_text(ctx: &Ctx, file: &MapFile) -> Result<(), MapError> {
    let name_at = ctx.loc.top_value("name");
    if file.name.trim().is_empty() {
        return Err(ctx.at(name_at, "the map name is empty".to_string()));
    }
    for (key, text, at, max) in [
        ("name", &file.name, name_at, limits::MAX_NAME_CHARS),
        (
            "description",
            &file.description,
            ctx.loc.top_value("description"),
            limits::MAX_DESCRIPTION_CHARS,
        ),
    ] {
        if let Some((i, ch)) = text.chars().enumerate().find(|(_, c)| c.is_control()) {
            return Err(ctx.at(
                ctx.loc.char_in_string(at, i).or(at),
                format!(
                    "the map {key} contains the control character U+{:04X}; control characters (escapes, tabs, newlines) are not allowed in it",
                    u32::from(ch)
                ),
            ));
        }
        let n = text.chars().count();
        if n > max {
            return Err(ctx.at(
                at,
                format!("the map {key} has {n} characters; the limit is {max}"),
            ));
        }
    }
    Ok(())
}

/// Every setting the map gives, against its range in [`limits`], at the setting's place.
fn check_settings(ctx: &Ctx, s: &Settings) -> Result<(), MapError> {
    let defaults = crate::irl::irlff::TrainConfig::default();
    let lambda = s.lambda.unwrap_or(defaults.lambda);
    let checks: [(&str, Option<Result<(), String>>); 7] = [
        ("step_thr", s.step_thr.map(limits::check_step_thr)),
        ("gamma", s.gamma.map(limits::check_gamma)),
        ("lr", s.lr.map(limits::check_lr)),
        ("iters", s.iters.map(limits::check_iters)),
        ("lambda", s.lambda.map(limits::check_lambda)),
        (
            "alpha_lambda",
            s.alpha_lambda.map(limits::check_alpha_lambda),
        ),
        (
            "lambda_min",
            s.lambda_min.map(|v| limits::check_lambda_min(v, lambda)),
        ),
    ];
    for (key, check) in checks {
        if let Some(Err(why)) = check {
            let at = ctx.loc.value_in(ctx.loc.top_value("settings"), key);
            return Err(ctx.at(at, format!("setting {why}")));
        }
    }
    Ok(())
}

fn version_message(v: i64) -> String {
    format!("map format version {v} is not supported; this build reads version {FORMAT_VERSION}")
}

/// A built world before its places are resolved, with where its start is written.
struct Built {
    mdp: Mdp,
    layout: Layout,
    /// Source offset of the start (the `S` character or the `start:` pose).
    start_at: Option<usize>,
    /// Human label of the start place.
    start_label: String,
}

/// Refuse more than `max` rows, or a row of more than `max` characters, before any row is
/// looked at cell by cell (`what`: "grid"; `rows`/`row`/`unit`: the words of its messages).
#[allow(clippy::too_many_arguments)]
fn check_side(
    ctx: &Ctx,
    list_at: Option<usize>,
    rows: &[String],
    what: &str,
    rows_word: &str,
    row_word: &str,
    unit: &str,
    max: usize,
) -> Result<(), MapError> {
    if rows.len() > max {
        return Err(ctx.at(
            ctx.loc.item(list_at, max).or(list_at),
            format!(
                "the {what} has {} {rows_word}; the limit is {max}",
                rows.len()
            ),
        ));
    }
    for (r, row) in rows.iter().enumerate() {
        let len = row.chars().count();
        if len > max {
            return Err(ctx.at(
                ctx.loc.item(list_at, r),
                format!("{row_word} {r} has {len} {unit}; the limit is {max}"),
            ));
        }
    }
    Ok(())
}

fn build_grid(ctx: &Ctx, cells: &[String]) -> Result<Built, MapError> {
    let cells_at = ctx.loc.world_value("cells");
    let Some(first) = cells.first() else {
        return Err(ctx.at(
            cells_at,
            "the grid has no rows; `cells` must list one string per row".to_string(),
        ));
    };
    let width = first.chars().count();
    if width == 0 {
        return Err(ctx.at(
            ctx.loc.item(cells_at, 0),
            "row 0 is empty; every row needs at least one cell".to_string(),
        ));
    }
    check_side(
        ctx,
        cells_at,
        cells,
        "grid",
        "rows",
        "row",
        "cells",
        limits::MAX_GRID_SIDE,
    )?;
    let mut start: Option<(usize, usize)> = None;
    let mut goal: Option<(usize, usize)> = None;
    let mut start_at = None;
    let mut rows = Vec::with_capacity(cells.len());
    for (r, row) in cells.iter().enumerate() {
        let row_at = ctx.loc.item(cells_at, r);
        for (c, ch) in row.chars().enumerate() {
            let here = || ctx.loc.char_in_string(row_at, c);
            match ch {
                '#' | '.' => {}
                'S' => {
                    if let Some((r0, c0)) = start {
                        return Err(ctx.at(
                            here(),
                            format!(
                                "a second start 'S' at Cell({r}, {c}); the first is at Cell({r0}, {c0}) and a map has exactly one start"
                            ),
                        ));
                    }
                    start = Some((r, c));
                    start_at = here();
                }
                'G' => {
                    if let Some((r0, c0)) = goal {
                        return Err(ctx.at(
                            here(),
                            format!(
                                "a second goal 'G' at Cell({r}, {c}); the first is at Cell({r0}, {c0}) and a map has exactly one goal"
                            ),
                        ));
                    }
                    goal = Some((r, c));
                }
                other => {
                    return Err(ctx.at(
                        here(),
                        format!(
                            "unknown cell character {other:?} in row {r}, column {c}; the legend is {GRID_LEGEND}"
                        ),
                    ));
                }
            }
        }
        let len = row.chars().count();
        if len != width {
            return Err(ctx.at(
                row_at,
                format!("row {r} has {len} cells but row 0 has {width}; all rows must have the same length"),
            ));
        }
        rows.push(row.as_bytes().to_vec());
    }
    let Some((sr, sc)) = start else {
        return Err(ctx.invalid(format!(
            "the grid has no start cell 'S' (legend: {GRID_LEGEND})"
        )));
    };
    if goal.is_none() {
        return Err(ctx.invalid(format!(
            "the grid has no goal cell 'G' (legend: {GRID_LEGEND})"
        )));
    }
    let (mdp, layout) = grid::build(&rows);
    Ok(Built {
        mdp,
        layout: Layout::Grid(layout),
        start_at,
        start_label: Place::Cell(sr as u32, sc as u32).to_string(),
    })
}

/// Why the car's bounding rectangle at `pose` leaves the raster or covers a blocking pixel.
///
/// The rectangle is `length x width` pixels for headings 0 and 2 and `width x length` for
/// 1 and 3, with `pose.x, pose.y` its top-left pixel (see [`Pose`]).
fn rect_clash(
    raster: &[u8],
    width: usize,
    height: usize,
    car: CarSpec,
    pose: Pose,
) -> Option<String> {
    let (w, h) = if pose.heading.is_multiple_of(2) {
        (i64::from(car.length), i64::from(car.width))
    } else {
        (i64::from(car.width), i64::from(car.length))
    };
    let (x, y) = (i64::from(pose.x), i64::from(pose.y));
    if x < 0 || y < 0 || x + w > width as i64 || y + h > height as i64 {
        return Some(format!(
            "its {w}x{h} rectangle at x {x}..{}, y {y}..{} leaves the {width}x{height} raster",
            x + w - 1,
            y + h - 1
        ));
    }
    for py in y..y + h {
        for px in x..x + w {
            let b = raster
                .get(py as usize * width + px as usize)
                .copied()
                .unwrap_or(b'#');
            if b == b'#' || b == b'C' {
                let what = if b == b'#' {
                    "a wall or white line '#'"
                } else {
                    "a parked car 'C'"
                };
                return Some(format!(
                    "its {w}x{h} rectangle covers {what} at x {px}, y {py}"
                ));
            }
        }
    }
    None
}

#[allow(clippy::too_many_arguments)]
fn build_parking(
    ctx: &Ctx,
    car: CarFile,
    step: i32,
    start: PoseFile,
    target: PoseFile,
    tolerance: i32,
    raster: &[String],
) -> Result<Built, MapError> {
    if car.length < 1 || car.width < 1 {
        return Err(ctx.at(
            ctx.loc.world_value("car"),
            format!(
                "the car must be at least 1 pixel long and wide; got length {}, width {}",
                car.length, car.width
            ),
        ));
    }
    let side = limits::MAX_RASTER_SIDE as i32;
    if car.length > side || car.width > side {
        return Err(ctx.at(
            ctx.loc.world_value("car"),
            format!(
                "the car is {}x{} pixels; the limit is {side} pixels each way (the raster's limit)",
                car.length, car.width
            ),
        ));
    }
    if step > side {
        return Err(ctx.at(
            ctx.loc.world_value("step"),
            format!("the step is {step} pixels; the limit is {side}"),
        ));
    }
    // Four corners, each at most a raster's width plus height away: larger is meaningless.
    let max_tolerance = 8 * side;
    if tolerance > max_tolerance {
        return Err(ctx.at(
            ctx.loc.world_value("tolerance"),
            format!("the tolerance is {tolerance}; the limit is {max_tolerance}"),
        ));
    }
    if step < 1 {
        return Err(ctx.at(
            ctx.loc.world_value("step"),
            format!("the step must be at least 1 pixel; got {step}"),
        ));
    }
    if tolerance < 0 {
        return Err(ctx.at(
            ctx.loc.world_value("tolerance"),
            format!("the tolerance must not be negative; got {tolerance}"),
        ));
    }
    for (key, p) in [("start", start), ("target", target)] {
        if p.heading > 3 {
            return Err(ctx.at(
                ctx.loc.world_value(key),
                format!(
                    "the {key} heading must be 0, 1, 2 or 3 (quarter turns); got {}",
                    p.heading
                ),
            ));
        }
    }
    let raster_at = ctx.loc.world_value("raster");
    let Some(first) = raster.first() else {
        return Err(ctx.at(
            raster_at,
            "the raster has no rows; `raster` must list one string per pixel row".to_string(),
        ));
    };
    let width = first.chars().count();
    if width == 0 {
        return Err(ctx.at(
            ctx.loc.item(raster_at, 0),
            "raster row 0 is empty; every row needs at least one pixel".to_string(),
        ));
    }
    check_side(
        ctx,
        raster_at,
        raster,
        "raster",
        "pixel rows",
        "raster row",
        "pixels",
        limits::MAX_RASTER_SIDE,
    )?;
    let height = raster.len();
    let mut pixels = Vec::with_capacity(width * height);
    for (y, row) in raster.iter().enumerate() {
        let row_at = ctx.loc.item(raster_at, y);
        for (x, ch) in row.chars().enumerate() {
            if !matches!(ch, '.' | 'y' | '#' | 'C') {
                return Err(ctx.at(
                    ctx.loc.char_in_string(row_at, x),
                    format!("unknown raster character {ch:?} at x {x}, y {y}; the legend is {RASTER_LEGEND}"),
                ));
            }
        }
        let len = row.chars().count();
        if len != width {
            return Err(ctx.at(
                row_at,
                format!("raster row {y} has {len} pixels but row 0 has {width}; all rows must have the same length"),
            ));
        }
        pixels.extend_from_slice(row.as_bytes());
    }
    let car = CarSpec {
        length: car.length,
        width: car.width,
    };
    let (start, target) = (start.pose(), target.pose());
    let start_at = ctx.loc.world_value("start");
    let target_at = ctx.loc.world_value("target");
    for (key, p, at) in [("start", start, start_at), ("target", target, target_at)] {
        if let Some(why) = rect_clash(&pixels, width, height, car, p) {
            return Err(ctx.at(
                at,
                format!("the {key} pose {} collides: {why}", pose_label(p)),
            ));
        }
    }
    let (mdp, layout) = parking::build(pixels, width, height, car, step, start, target, tolerance)
        .map_err(|e| {
            ctx.at(
                ctx.loc.top_value("world"),
                format!("the parking lot cannot be built: {e}"),
            )
        })?;
    for (key, p, at) in [("start", start, start_at), ("target", target, target_at)] {
        if let Some(why) = layout.collision_reason(p) {
            return Err(ctx.at(
                at,
                format!("the {key} pose {} collides: {why}", pose_label(p)),
            ));
        }
    }
    if mdp.goals.is_empty() {
        return Err(ctx.at(
            target_at,
            format!(
                "no pose within tolerance {tolerance} of the target {} is reachable from the start",
                pose_label(target)
            ),
        ));
    }
    if layout.state_of(target).is_none() {
        return Err(ctx.at(
            target_at,
            format!(
                "the target pose {} is not reachable from the start",
                pose_label(target)
            ),
        ));
    }
    Ok(Built {
        mdp,
        layout: Layout::Parking(layout),
        start_at,
        start_label: pose_label(start),
    })
}

/// The three place lists of a map file.
#[derive(Clone, Copy, PartialEq, Eq)]
enum List {
    Subgoals,
    TestStarts,
    TrainStarts,
}

impl List {
    fn key(self) -> &'static str {
        match self {
            List::Subgoals => "subgoals",
            List::TestStarts => "test_starts",
            List::TrainStarts => "train_starts",
        }
    }

    fn noun(self) -> &'static str {
        match self {
            List::Subgoals => "subgoal",
            List::TestStarts => "test start",
            List::TrainStarts => "train start",
        }
    }
}

struct Places {
    subgoals: Vec<StateId>,
    test_starts: Vec<StateId>,
    train_starts: Vec<StateId>,
}

/// The state of one place, or why it is not a usable state (a sentence naming the place).
fn place_state(layout: &Layout, noun: &str, place: Place) -> Result<StateId, String> {
    match (layout, place) {
        (Layout::Grid(g), Place::Cell(r, c)) => grid_state(g, noun, place, r as usize, c as usize),
        (Layout::Grid(_), Place::Pose { .. }) => Err(format!(
            "{noun} {place} is a car pose, but this is a grid map; write grid places as Cell(row, col)"
        )),
        (Layout::Parking(_), Place::Cell(..)) => Err(format!(
            "{noun} {place} is a grid cell, but this is a parking map; write places as Pose(x: .., y: .., heading: ..)"
        )),
        (Layout::Parking(p), Place::Pose { x, y, heading }) => parking_state(p, noun, place, Pose { x, y, heading }),
    }
}

fn grid_state(
    g: &GridLayout,
    noun: &str,
    place: Place,
    r: usize,
    c: usize,
) -> Result<StateId, String> {
    if r >= g.rows || c >= g.cols {
        return Err(format!(
            "{noun} {place} is off the grid, which has {} rows and {} columns (0-based)",
            g.rows, g.cols
        ));
    }
    g.state_at_cell(r, c)
        .ok_or_else(|| format!("{noun} {place} is in a wall"))
}

fn parking_state(
    p: &ParkingLayout,
    noun: &str,
    place: Place,
    pose: Pose,
) -> Result<StateId, String> {
    if pose.heading > 3 {
        return Err(format!(
            "{noun} {place} has heading {}; headings are 0, 1, 2 or 3 (quarter turns)",
            pose.heading
        ));
    }
    if let Some(why) = p.collision_reason(pose) {
        return Err(format!("{noun} {place} collides: {why}"));
    }
    p.state_of(pose)
        .ok_or_else(|| format!("{noun} {place} is not reachable from the start"))
}

fn resolve_places(ctx: &Ctx, file: &MapFile, built: &Built) -> Result<Places, MapError> {
    let mdp = &built.mdp;
    let start = mdp.start;
    let preds = Predecessors::new(mdp);
    let to_goal = paths::distances_to(mdp, &preds, &mdp.goals);
    let from_start = paths::distances_from(mdp, start);
    if to_goal.get(start as usize).is_none_or(|&d| d == UNREACHED) {
        return Err(ctx.at(
            built.start_at,
            format!(
                "the goal is not reachable from the start {}",
                built.start_label
            ),
        ));
    }

    // Resolve each list to states: kind, bounds, walls, collisions, duplicates.
    let resolve = |list: List, places: &[Place]| -> Result<Vec<StateId>, MapError> {
        let list_at = ctx.loc.top_value(list.key());
        let mut seen: HashMap<StateId, usize> = HashMap::new();
        let mut out = Vec::with_capacity(places.len());
        for (i, &place) in places.iter().enumerate() {
            let at = || ctx.loc.item(list_at, i);
            let s =
                place_state(&built.layout, list.noun(), place).map_err(|msg| ctx.at(at(), msg))?;
            if let Some(&j) = seen.get(&s) {
                return Err(ctx.at(
                    at(),
                    format!(
                        "{} {place} is listed twice in `{}` (items {} and {}, counting from 1)",
                        list.noun(),
                        list.key(),
                        j + 1,
                        i + 1
                    ),
                ));
            }
            seen.insert(s, i);
            out.push(s);
        }
        Ok(out)
    };
    for (list, places) in [
        (List::Subgoals, &file.subgoals),
        (List::TestStarts, &file.test_starts),
        (List::TrainStarts, &file.train_starts),
    ] {
        if places.len() > limits::MAX_PLACES {
            return Err(ctx.at(
                ctx.loc
                    .item(ctx.loc.top_value(list.key()), limits::MAX_PLACES)
                    .or(ctx.loc.top_value(list.key())),
                format!(
                    "`{}` lists {} places; the limit is {}",
                    list.key(),
                    places.len(),
                    limits::MAX_PLACES
                ),
            ));
        }
    }
    let subgoals = resolve(List::Subgoals, &file.subgoals)?;
    let test_starts = resolve(List::TestStarts, &file.test_starts)?;
    let train_listed = resolve(List::TrainStarts, &file.train_starts)?;

    if test_starts.is_empty() {
        return Err(ctx.at(
            ctx.loc.top_value("test_starts"),
            "`test_starts` is empty; list at least one start for the test tasks".to_string(),
        ));
    }
    for (i, &s) in test_starts.iter().enumerate() {
        if s == start {
            return Err(ctx.at(
                ctx.loc.item(ctx.loc.top_value("test_starts"), i),
                format!(
                    "test start {} is the map's start, which is always a training start; test and training starts must be disjoint",
                    file.test_starts[i]
                ),
            ));
        }
    }
    for (i, &s) in train_listed.iter().enumerate() {
        if test_starts.contains(&s) {
            return Err(ctx.at(
                ctx.loc.item(ctx.loc.top_value("train_starts"), i),
                format!(
                    "train start {} is also a test start; test and training starts must be disjoint",
                    file.train_starts[i]
                ),
            ));
        }
    }

    // Reachability: subgoals from the start, the goal from every subgoal and start.
    let unreached = |d: &[u32], s: StateId| d.get(s as usize).is_none_or(|&d| d == UNREACHED);
    for (i, &s) in subgoals.iter().enumerate() {
        let at = || ctx.loc.item(ctx.loc.top_value("subgoals"), i);
        let at_goal = mdp.is_goal.get(s as usize).copied().unwrap_or(false);
        if s == start || at_goal {
            let what = if s == start {
                "the map's start"
            } else {
                "at the goal"
            };
            return Err(ctx.at(
                at(),
                format!(
                    "subgoal {} is {what}, which would make a subtask of zero steps; a subgoal lies between the start and the goal",
                    file.subgoals[i]
                ),
            ));
        }
        if unreached(&from_start, s) {
            return Err(ctx.at(
                at(),
                format!(
                    "subgoal {} is not reachable from the start {}",
                    file.subgoals[i], built.start_label
                ),
            ));
        }
        if unreached(&to_goal, s) {
            return Err(ctx.at(
                at(),
                format!(
                    "the goal is not reachable from subgoal {}",
                    file.subgoals[i]
                ),
            ));
        }
    }
    for (list, states, places) in [
        (List::TestStarts, &test_starts, &file.test_starts),
        (List::TrainStarts, &train_listed, &file.train_starts),
    ] {
        for (i, &s) in states.iter().enumerate() {
            let at = || ctx.loc.item(ctx.loc.top_value(list.key()), i);
            if unreached(&to_goal, s) {
                return Err(ctx.at(
                    at(),
                    format!(
                        "the goal is not reachable from {} {}",
                        list.noun(),
                        places[i]
                    ),
                ));
            }
            if mdp.is_goal.get(s as usize).copied().unwrap_or(false) {
                return Err(ctx.at(
                    at(),
                    format!(
                        "{} {} is already at the goal; a start must be away from it",
                        list.noun(),
                        places[i]
                    ),
                ));
            }
        }
    }

    let mut train_starts = Vec::with_capacity(train_listed.len() + 1);
    train_starts.push(start);
    train_starts.extend(train_listed.into_iter().filter(|&s| s != start));
    Ok(Places {
        subgoals,
        test_starts,
        train_starts,
    })
}

/// The path label and the source locator, for building errors.
struct Ctx<'a> {
    path: &'a str,
    loc: Locator<'a>,
}

impl Ctx<'_> {
    /// An error at token `tok` (`path:line:col: msg`), or without a place if `tok` is `None`.
    fn at(&self, tok: Option<usize>, msg: String) -> MapError {
        match tok.and_then(|t| self.loc.offset(t)) {
            Some(off) => {
                let (line, col) = self.loc.line_col(off);
                MapError::At {
                    path: self.path.to_string(),
                    line,
                    col,
                    msg,
                }
            }
            None => self.invalid(msg),
        }
    }

    fn invalid(&self, msg: String) -> MapError {
        MapError::Invalid {
            path: self.path.to_string(),
            msg,
        }
    }
}

// ---- Locating places in the source text ----------------------------------------------------

/// The kind of a significant token of RON source.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    Open,
    Close,
    Comma,
    Colon,
    Ident,
    /// A string literal; `raw` strings have no escapes.
    Str {
        raw: bool,
    },
    Other,
}

/// A token: its kind, byte range, and the bracket depth it sits at.
#[derive(Debug, Clone, Copy)]
struct Tok {
    kind: Kind,
    start: usize,
    end: usize,
    depth: usize,
}

/// A lightweight tokenizer over RON text that finds where keys, list items and characters of
/// string literals are, so semantic errors can point at `line:col`.
///
/// It skips whitespace, `//` and (nested) `/* */` comments and string literals, and tracks
/// bracket depth. It never fails: on malformed text the answers are just less precise.
/// Positions returned are *pseudo tokens*: indices into `toks`, or, past `toks.len()`,
/// raw byte offsets (for characters inside strings).
struct Locator<'a> {
    src: &'a str,
    toks: Vec<Tok>,
}

impl<'a> Locator<'a> {
    fn new(src: &'a str) -> Self {
        let b = src.as_bytes();
        let mut toks = Vec::new();
        let mut depth = 0usize;
        let mut i = 0;
        let push = |toks: &mut Vec<Tok>, kind, start, end, depth| {
            toks.push(Tok {
                kind,
                start,
                end,
                depth,
            })
        };
        while i < b.len() {
            let c = b[i];
            match c {
                b' ' | b'\t' | b'\r' | b'\n' => i += 1,
                b'/' if b.get(i + 1) == Some(&b'/') => {
                    while i < b.len() && b[i] != b'\n' {
                        i += 1;
                    }
                }
                b'/' if b.get(i + 1) == Some(&b'*') => {
                    let mut nest = 0usize;
                    while i < b.len() {
                        if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                            nest += 1;
                            i += 2;
                        } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                            nest = nest.saturating_sub(1);
                            i += 2;
                            if nest == 0 {
                                break;
                            }
                        } else {
                            i += 1;
                        }
                    }
                }
                b'(' | b'[' | b'{' => {
                    push(&mut toks, Kind::Open, i, i + 1, depth);
                    depth += 1;
                    i += 1;
                }
                b')' | b']' | b'}' => {
                    depth = depth.saturating_sub(1);
                    push(&mut toks, Kind::Close, i, i + 1, depth);
                    i += 1;
                }
                b',' => {
                    push(&mut toks, Kind::Comma, i, i + 1, depth);
                    i += 1;
                }
                b':' => {
                    push(&mut toks, Kind::Colon, i, i + 1, depth);
                    i += 1;
                }
                b'"' => {
                    let start = i;
                    i += 1;
                    while i < b.len() && b[i] != b'"' {
                        i += if b[i] == b'\\' { 2 } else { 1 };
                    }
                    i = (i + 1).min(b.len());
                    push(&mut toks, Kind::Str { raw: false }, start, i, depth);
                }
                b'r' if matches!(b.get(i + 1), Some(b'"') | Some(b'#'))
                    && raw_string_hashes(b, i + 1).is_some() =>
                {
                    let start = i;
                    let hashes = raw_string_hashes(b, i + 1).unwrap_or(0);
                    i += 1 + hashes + 1;
                    loop {
                        if i >= b.len() {
                            break;
                        }
                        if b[i] == b'"' && (1..=hashes).all(|k| b.get(i + k) == Some(&b'#')) {
                            i += 1 + hashes;
                            break;
                        }
                        i += 1;
                    }
                    i = i.min(b.len());
                    push(&mut toks, Kind::Str { raw: true }, start, i, depth);
                }
                c if c.is_ascii_alphabetic() || c == b'_' => {
                    let start = i;
                    while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                        i += 1;
                    }
                    push(&mut toks, Kind::Ident, start, i, depth);
                }
                _ => {
                    let start = i;
                    while i < b.len() && !b"()[]{},:\" \t\r\n/".contains(&b[i]) {
                        i += 1;
                    }
                    if i == start {
                        i += 1; // a lone '/' that starts no comment
                    }
                    push(&mut toks, Kind::Other, start, i, depth);
                }
            }
        }
        Locator { src, toks }
    }

    fn text(&self, t: &Tok) -> &str {
        self.src.get(t.start..t.end).unwrap_or("")
    }

    /// Byte offset of a pseudo token (see the type's doc).
    fn offset(&self, tok: usize) -> Option<usize> {
        match self.toks.get(tok) {
            Some(t) => Some(t.start),
            None => tok.checked_sub(self.toks.len()),
        }
    }

    /// 1-based line and column (in characters) of a byte offset.
    fn line_col(&self, off: usize) -> (usize, usize) {
        line_col(self.src, off)
    }

    /// The index of the bracket closing the one opened at `open` (or `toks.len()`).
    fn close_of(&self, open: usize) -> usize {
        let depth = match self.toks.get(open) {
            Some(t) => t.depth,
            None => return self.toks.len(),
        };
        (open + 1..self.toks.len())
            .find(|&j| self.toks[j].kind == Kind::Close && self.toks[j].depth == depth)
            .unwrap_or(self.toks.len())
    }

    /// The token range inside the bracketed value starting at `tok` (`(..)`, `[..]`, or
    /// `Name(..)`), with the depth of its items.
    fn inside(&self, tok: usize) -> Option<(usize, usize, usize)> {
        let t = self.toks.get(tok)?;
        let open = match t.kind {
            Kind::Open => tok,
            Kind::Ident if self.toks.get(tok + 1)?.kind == Kind::Open => tok + 1,
            _ => return None,
        };
        let depth = self.toks.get(open)?.depth + 1;
        Some((open + 1, self.close_of(open), depth))
    }

    /// The first token of the value of `key:` inside the bracketed value at `container`.
    fn value_in(&self, container: Option<usize>, key: &str) -> Option<usize> {
        let (lo, hi, depth) = self.inside(container?)?;
        (lo..hi)
            .find(|&j| {
                let t = &self.toks[j];
                t.depth == depth
                    && t.kind == Kind::Ident
                    && self.text(t) == key
                    && self.toks.get(j + 1).is_some_and(|n| n.kind == Kind::Colon)
            })
            .map(|j| j + 2)
            .filter(|&j| j < hi)
    }

    /// The top-level struct: the first `(` at depth 0 (after any `#![...]` attributes).
    fn top(&self) -> Option<usize> {
        self.toks
            .iter()
            .position(|t| t.kind == Kind::Open && t.depth == 0 && self.text(t) == "(")
    }

    /// The first token of a top-level key's value (`version`, `subgoals`, ...).
    fn top_value(&self, key: &str) -> Option<usize> {
        self.value_in(self.top(), key)
    }

    /// The first token of a key's value inside `world: Kind(...)` (`cells`, `raster`, `start`...).
    fn world_value(&self, key: &str) -> Option<usize> {
        self.value_in(self.top_value("world"), key)
    }

    /// The first token of item `n` (0-based) of the list value at `list`.
    fn item(&self, list: Option<usize>, n: usize) -> Option<usize> {
        let list = list?;
        if self.text(self.toks.get(list)?) != "[" {
            return None;
        }
        let (lo, hi, depth) = self.inside(list)?;
        let mut seen = 0;
        let mut at = lo;
        for j in lo..hi {
            if seen == n {
                break;
            }
            let t = &self.toks[j];
            if t.kind == Kind::Comma && t.depth == depth {
                seen += 1;
                at = j + 1;
            }
        }
        (seen == n && at < hi).then_some(at)
    }

    /// The `version: N` value of an (unparseable) file, with its token.
    fn version_token(&self) -> Option<(i64, usize)> {
        let tok = self.top_value("version")?;
        let t = self.toks.get(tok)?;
        if t.kind != Kind::Other {
            return None;
        }
        self.text(t).parse().ok().map(|v| (v, tok))
    }

    /// The pseudo token of character `n` (0-based, decoded) of the string literal at `tok`.
    fn char_in_string(&self, tok: Option<usize>, n: usize) -> Option<usize> {
        let t = self.toks.get(tok?)?;
        let Kind::Str { raw } = t.kind else {
            return None;
        };
        let lit = self.src.get(t.start..t.end)?;
        let body_start = lit.find('"')? + 1;
        let mut chars = lit[body_start..].char_indices().peekable();
        let mut k = 0;
        while let Some((i, ch)) = chars.next() {
            if ch == '"' {
                return None;
            }
            if k == n {
                return Some(self.toks.len() + t.start + body_start + i);
            }
            if ch == '\\' && !raw {
                // Skip the escape: `\x`, `\xNN`, `\u{...}`.
                match chars.next() {
                    Some((_, 'x')) => {
                        chars.next();
                        chars.next();
                    }
                    Some((_, 'u')) => {
                        for (_, c) in chars.by_ref() {
                            if c == '}' {
                                break;
                            }
                        }
                    }
                    _ => {}
                }
            }
            k += 1;
        }
        None
    }
}

/// 1-based line and column (in characters) of byte offset `off` of `src`.
fn line_col(src: &str, off: usize) -> (usize, usize) {
    let mut off = off.min(src.len());
    while !src.is_char_boundary(off) {
        off -= 1;
    }
    let before = &src[..off];
    let line = 1 + before.matches('\n').count();
    let line_start = before.rfind('\n').map_or(0, |p| p + 1);
    let col = 1 + before[line_start..].chars().count();
    (line, col)
}

/// The number of `#` of a raw string starting at `b[i]` (after the `r`), if one starts there.
fn raw_string_hashes(b: &[u8], i: usize) -> Option<usize> {
    let hashes = b.get(i..)?.iter().take_while(|&&c| c == b'#').count();
    (b.get(i + hashes) == Some(&b'"')).then_some(hashes)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "// a map\n(\n    version: 1,\n    name: \"t\",\n    world: Grid(\n        cells: [\n            \"#####\",\n            \"#S.G#\", // row 1\n            \"#####\",\n        ],\n    ),\n    subgoals: [Cell(1, 2)],\n    test_starts: [ /* x, */ Cell(1, 2), Cell(9, 9)],\n)\n";

    fn pos(loc: &Locator, tok: Option<usize>) -> Option<(usize, usize)> {
        tok.and_then(|t| loc.offset(t)).map(|o| loc.line_col(o))
    }

    #[test]
    fn locator_finds_keys_items_and_chars() {
        let loc = Locator::new(SMALL);
        assert_eq!(pos(&loc, loc.top_value("version")), Some((3, 14)));
        let cells = loc.world_value("cells");
        assert_eq!(pos(&loc, cells), Some((6, 16)));
        assert_eq!(pos(&loc, loc.item(cells, 1)), Some((8, 13)));
        assert_eq!(pos(&loc, loc.item(cells, 3)), None);
        assert_eq!(
            pos(&loc, loc.char_in_string(loc.item(cells, 1), 3)),
            Some((8, 17))
        );
        let tests = loc.top_value("test_starts");
        assert_eq!(pos(&loc, loc.item(tests, 1)), Some((13, 41)));
        assert_eq!(loc.version_token().map(|v| v.0), Some(1));
    }

    #[test]
    fn small_map_loads() {
        let src = SMALL.replace(", Cell(9, 9)", "");
        let w = parse_world(&src, "t.ron").expect("valid");
        assert_eq!(w.mdp.n_states, 3);
        assert_eq!(w.subgoals, vec![1]);
        assert_eq!(w.test_starts, vec![1]);
        assert_eq!(w.train_starts, vec![0]);
    }

    #[test]
    fn test_start_off_grid_points_at_it() {
        let err = parse_world(SMALL, "t.ron").unwrap_err().to_string();
        assert_eq!(
            err,
            "t.ron:13:41: test start Cell(9, 9) is off the grid, which has 3 rows and 5 columns (0-based)"
        );
    }

    #[test]
    fn escapes_and_raw_strings_are_located() {
        let src = "(version: 1, name: \"t\", world: Grid(cells: [r#\"#S.G#\"#, \"#\\u{2e}x#\"]), test_starts: [])";
        let err = parse_world(src, "t").unwrap_err().to_string();
        assert_eq!(
            err,
            "t:1:65: unknown cell character 'x' in row 1, column 2; the legend is '#' wall, '.' free, 'S' start, 'G' goal"
        );
    }

    #[test]
    fn unknown_fields_in_variants_are_refused() {
        let grid = SMALL.replace("cells: [", "rows: 3, cells: [");
        let err = parse_world(&grid, "t").unwrap_err().to_string();
        assert!(
            err.starts_with("t:6:9: cannot parse the map: Unexpected field named `rows`"),
            "{err}"
        );
        let pose = SMALL.replace("Cell(9, 9)", "Pose(x: 1, y: 2, heading: 0, z: 3)");
        let err = parse_world(&pose, "t").unwrap_err().to_string();
        assert!(err.contains("Unexpected field named `z`"), "{err}");
    }

    #[test]
    fn garbage_never_panics() {
        for src in [
            "",
            "(",
            ")",
            "\"",
            "r#\"",
            "/*",
            "(version: 2",
            "(version:",
            "[[[",
            "é(:",
            "/",
            "(world: Grid(cells: [\"\"]))",
        ] {
            let _ = parse_world(src, "g");
            let loc = Locator::new(src);
            let _ = loc.item(loc.world_value("cells"), 0);
            let _ = loc.char_in_string(Some(0), 3);
            let _ = loc.version_token();
        }
    }
}
