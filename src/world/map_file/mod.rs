//! The RON map file format (version 1) and its loading into a validated `World`.
//!
//! A map file names a world (a grid of cells or a parking-lot raster with a car) and the
//! teaching protocol's places: the critical subgoals, the test tasks' starts and the
//! training starts. Loading never panics: every problem becomes a [`MapError`] whose
//! message is one sentence, pointing at `path:line:col` whenever there is a place to point at.
//!
//! A grid may name terrain classes, `terrain: [(char: 'm', name: "mud", cost: 4.0)]` inside
//! `Grid(..)`: entering a cell of that character costs `cost` (a stay re-enters its own cell),
//! while `.`, `S` and `G` are always plain, cost 1, and no class may use them or `#`. The costs
//! are the world's hidden truth: the expert, the oracle and the evaluation read them, no
//! learner does. `settings: (cost_thr: Some(3.0))` sets the extra cost a subtask may take.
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

mod build;
mod locate;
mod places;
pub mod read;
mod schema;
pub mod source;
mod table;

pub use table::world_of;

pub use schema::{
    MapFile, ParkingSpec, Place, Settings, TableSpec, TerrainSpec, WorldSpec, FORMAT_VERSION,
};
pub use source::{sha256_hex, MapSource, BUNDLED_GRID12, DEFAULT_MAP};

use super::error::FileAt;
use super::{limits, Geometry, MapError, Task, World};
use build::{build_grid, build_parking, Built};
use locate::{line_col, Locator};
use places::{resolve_places, Places};
use read::read_capped;
use std::path::Path;

/// Read and validate the map file at `path`.
///
/// The file may be a regular file or a pipe (`--map <(cat map.ron)`); it is read with a cap of
/// [`limits::MAX_MAP_BYTES`], and a named pipe with no writer gives an error instead of a hang.
/// Directories and devices are refused before anything is read. The same as
/// [`MapSource::read`] then [`MapSource::world`], for a caller that needs no hash.
///
/// ```
/// use hiirl::world::{map_file::load_world, paths};
///
/// let world = load_world("maps/grid12.ron".as_ref())?;
/// let mdp = &world.mdp;
/// let best = paths::shortest_path(mdp, mdp.start, &mdp.goals).expect("the goal is reachable");
/// assert_eq!(best.actions.len(), 24); // grid12's optimal steps (hiirl info maps/grid12.ron)
/// // A map that cannot be read is an error naming the file (a malformed one adds line:col).
/// let err = hiirl::world::map_file::load_world("maps/no-such-map.ron".as_ref()).unwrap_err();
/// assert!(err.to_string().contains("no-such-map.ron"));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn load_world(path: &Path) -> Result<World, MapError> {
    MapSource::read(path)?.world()
}

/// Read a map file's bytes as [`load_world`] does (capped, pipe-safe), without parsing them.
pub(crate) fn read_map_bytes(path: &Path) -> Result<Vec<u8>, MapError> {
    read_capped(path, &path.display().to_string())
}

/// Map file bytes as text, byte-order mark kept; invalid UTF-8 is refused at the `line:col`
/// (counted after a byte-order mark) of its first bad byte.
pub(crate) fn map_text<'a>(bytes: &'a [u8], path_label: &str) -> Result<&'a str, MapError> {
    std::str::from_utf8(bytes).map_err(|e| {
        let body = bytes.strip_prefix(UTF8_BOM.as_bytes()).unwrap_or(bytes);
        let skipped = bytes.len() - body.len();
        let good = e.valid_up_to() - skipped;
        // The prefix before the first bad byte is valid UTF-8 by definition.
        let prefix = std::str::from_utf8(&body[..good]).unwrap_or("");
        let (line, col) = line_col(prefix, prefix.len());
        let bad = body.get(good).copied().unwrap_or(0);
        MapError::At {
            at: FileAt {
                path: path_label.to_string(),
                line,
                col,
            },
            msg: format!(
                "the map file is not valid UTF-8: byte 0x{bad:02X} at byte offset {good} starts no character; save the file as UTF-8"
            ),
        }
    })
}

/// The UTF-8 byte-order mark some editors write at the start of a file.
const UTF8_BOM: &str = "\u{feff}";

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
    let text = plain_text(src);
    let src = text.as_ref();
    let ctx = Ctx {
        path: path_label,
        loc: Locator::new(src),
    };
    let file: MapFile = match schema::ron_options().from_str(src) {
        Ok(file) => file,
        Err(err) => return Err(parse_failure(&ctx, &err)),
    };
    if file.version != FORMAT_VERSION {
        return Err(ctx.at(ctx.loc.top_value("version"), version_message(file.version)));
    }
    check_text(&ctx, &file)?;
    let parking = matches!(file.world, WorldSpec::Parking(_));
    check_settings(&ctx, &file.settings, parking)?;
    let built = match &file.world {
        WorldSpec::Grid { cells, terrain } => build_grid(&ctx, cells, terrain)?,
        WorldSpec::Parking(spec) => build_parking(&ctx, spec)?,
        WorldSpec::Table(spec) => table::build_table(&ctx, spec)?,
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
    Ok(assemble(file, built, places))
}

/// The text as the loader reads it: a leading byte-order mark skipped, and CR-only line
/// endings (classic Mac) read as line feeds, byte for byte, so positions stay right (a text
/// with any LF is left as it is).
fn plain_text(src: &str) -> std::borrow::Cow<'_, str> {
    let src = src.strip_prefix(UTF8_BOM).unwrap_or(src);
    if src.contains('\r') && !src.contains('\n') {
        std::borrow::Cow::Owned(src.replace('\r', "\n"))
    } else {
        std::borrow::Cow::Borrowed(src)
    }
}

/// Why text that does not parse as a map file fails: a version other than 1 (a newer format
/// may not parse as version 1), a setting's own message, or RON's at its position.
fn parse_failure(ctx: &Ctx, err: &ron::error::SpannedError) -> MapError {
    if let Some((v, at)) = ctx.loc.version_token() {
        if v != FORMAT_VERSION {
            return ctx.at(Some(at), version_message(v));
        }
    }
    let pos = err.span.start;
    if let Some(e) = setting_parse_error(ctx, (pos.line, pos.col), &err.code) {
        return e;
    }
    MapError::At {
        at: FileAt {
            path: ctx.path.to_string(),
            line: pos.line.max(1),
            col: pos.col.max(1),
        },
        msg: format!("cannot parse the map: {}", err.code),
    }
}

/// The world of a checked map file, its places resolved: the subgoal regions' near lists
/// added (the tolerance as set, else the parking lot's own).
fn assemble(file: MapFile, built: Built, places: Places) -> World {
    let tolerance = file
        .settings
        .subgoal_tolerance
        .unwrap_or(match &built.layout {
            Geometry::Grid(_) | Geometry::Table(_) => 0,
            Geometry::Parking(p) => u32::try_from(p.tolerance).unwrap_or(0),
        });
    let near = super::region::near_lists(&built.layout, tolerance);
    World {
        name: file.name,
        description: file.description,
        mdp: built.mdp.with_near(near),
        layout: built.layout,
        task: Task {
            subgoals: places.subgoals,
            test_starts: places.test_starts,
            train_starts: places.train_starts,
        },
        settings: file.settings,
    }
}

/// Parse map source text into its [`MapFile`] without validating it, so that `hiirl edit` can
/// open a map the loader refuses and fix it; text that does not parse as a version-1 map file is
/// refused with [`parse_world`]'s message. Only the editor reads it (feature `tui`).
#[cfg(feature = "tui")]
pub(crate) fn parse_map_file(src: &str, path_label: &str) -> Result<MapFile, MapError> {
    let body = plain_text(src);
    match schema::ron_options().from_str::<MapFile>(&body) {
        Ok(file) if file.version == FORMAT_VERSION => Ok(file),
        _ => Err(match parse_world(src, path_label) {
            Err(e) => e,
            Ok(_) => MapError::Invalid {
                path: path_label.to_string(),
                msg: "the map file cannot be read for editing".to_string(),
            },
        }),
    }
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
        if key == "name" {
            if let Some((i, why)) = limits::hidden_format_in(text) {
                return Err(ctx.at(
                    ctx.loc.char_in_string(at, i).or(at),
                    format!("the map name {why}"),
                ));
            }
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
fn check_settings(ctx: &Ctx, s: &Settings, parking: bool) -> Result<(), MapError> {
    let lambda = s.lambda.unwrap_or(limits::DEFAULT_LAMBDA);
    let checks: [(&str, Option<Result<(), String>>); 9] = [
        ("step_thr", s.step_thr.map(limits::check_step_thr)),
        ("cost_thr", s.cost_thr.map(limits::check_cost_thr)),
        (
            "subgoal_tolerance",
            s.subgoal_tolerance
                .map(|v| limits::check_subgoal_tolerance(v, parking)),
        ),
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

/// The settings a map may give, with whether each takes a whole number (else any number).
const SETTING_KINDS: [(&str, bool); 9] = [
    ("step_thr", true),
    ("cost_thr", false),
    ("subgoal_tolerance", true),
    ("gamma", false),
    ("lr", false),
    ("iters", true),
    ("lambda", false),
    ("alpha_lambda", false),
    ("lambda_min", false),
];

/// A parse error inside `settings: (..)`, told as the setting it is in and what to write there
/// (serde alone says "Integer is out of bounds" or "Expected option" without naming it), at the
/// setting's value; `None` when the error `at` (line, col) is not inside a setting's value.
fn setting_parse_error(
    ctx: &Ctx,
    at: (usize, usize),
    code: &ron::error::Error,
) -> Option<MapError> {
    let settings = ctx.loc.top_value("settings")?;
    let pos = |tok: usize| ctx.loc.offset(tok).map(|o| ctx.loc.line_col(o));
    if pos(settings)? > at {
        return None;
    }
    // The setting whose key comes last at or before the error's place (serde may point at the
    // space before a value); `value_in` gives the value's token, two after its key's.
    let (key, integer, tok) = SETTING_KINDS
        .iter()
        .filter_map(|&(key, integer)| {
            let tok = ctx.loc.value_in(Some(settings), key)?;
            (pos(tok.checked_sub(2)?)? <= at).then_some((key, integer, tok))
        })
        .max_by_key(|&(_, _, tok)| tok)?;
    let written = ctx.loc.value_text(Some(tok)).unwrap_or("");
    // Past the value's end the error is not this setting's (e.g. an unknown key after it).
    let end = ctx.loc.offset(tok)? + written.len();
    if ctx.loc.line_col(end) < at {
        return None;
    }
    let bare = !written.starts_with("Some") && written != "None";
    let number = written.parse::<f64>().ok().filter(|v| v.is_finite());
    let fix = match number {
        // A bare number that fits: it only lacks its Some(..).
        Some(v)
            if bare && (!integer || (v >= 0.0 && v.fract() == 0.0 && !written.contains('.'))) =>
        {
            format!("write Some({written})")
        }
        _ if integer => {
            "write a whole number 0 or more inside Some(..), e.g. Some(3), or None for the default"
                .to_string()
        }
        _ => "write a number inside Some(..), e.g. Some(3.0), or None for the default".to_string(),
    };
    let what = if integer {
        "a whole number"
    } else {
        "a number"
    };
    Some(ctx.at(
        Some(tok),
        format!("setting {key} cannot be read ({code}): it takes {what}; {fix}"),
    ))
}

fn version_message(v: i64) -> String {
    format!("map format version {v} is not supported; this build reads version {FORMAT_VERSION}")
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
                    at: FileAt {
                        path: self.path.to_string(),
                        line,
                        col,
                    },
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
        assert_eq!(w.task.subgoals, vec![1]);
        assert_eq!(w.task.test_starts, vec![1]);
        assert_eq!(w.task.train_starts, vec![0]);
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
