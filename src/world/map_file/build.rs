//! Building a checked world from the schema's `world` value: the grid or the parking lot.

use super::schema::{pose_label, ParkingSpec, Place, TerrainSpec};
use super::Ctx;
use crate::world::grid;
use crate::world::parking::{self, CarSpec, ParkingLayout, Pose};
use crate::world::{limits, Geometry, MapError, Mdp};

/// The legend of grid `cells` rows, as written in error messages.
const GRID_LEGEND: &str = "'#' wall, '.' free, 'S' start, 'G' goal";
/// The legend of parking `raster` rows, as written in error messages.
const RASTER_LEGEND: &str =
    "'.' free asphalt, 'y' centre-line paint, '#' white line or wall, 'C' parked car";

/// A built world before its places are resolved, with where its start is written.
pub(super) struct Built {
    pub(super) mdp: Mdp,
    pub(super) layout: Geometry,
    /// Source offset of the start (the `S` character or the `start:` pose).
    pub(super) start_at: Option<usize>,
    /// Human label of the start place.
    pub(super) start_label: String,
}

/// The words of one kind of row list (`cells` or `raster`) in its size messages.
struct Side {
    /// The list's key inside `world` ("cells").
    key: &'static str,
    /// What the list draws ("grid").
    what: &'static str,
    /// Its rows ("rows").
    rows: &'static str,
    /// One row ("row").
    row: &'static str,
    /// What one string of the list is ("row").
    line: &'static str,
    /// What a row holds ("cells").
    unit: &'static str,
    /// One of what a row holds ("cell").
    unit_one: &'static str,
    /// The most rows, and the most characters in a row.
    max: usize,
}

const GRID_SIDE: Side = Side {
    key: "cells",
    what: "grid",
    rows: "rows",
    row: "row",
    line: "row",
    unit: "cells",
    unit_one: "cell",
    max: limits::MAX_GRID_SIDE,
};

const RASTER_SIDE: Side = Side {
    key: "raster",
    what: "raster",
    rows: "pixel rows",
    row: "raster row",
    line: "pixel row",
    unit: "pixels",
    unit_one: "pixel",
    max: limits::MAX_RASTER_SIDE,
};

/// The list's place and the width of its row 0, after refusing an empty list, an empty row 0
/// and a list over its size limits (see [`check_side`]).
fn check_rows(ctx: &Ctx, rows: &[String], side: &Side) -> Result<(Option<usize>, usize), MapError> {
    let list_at = ctx.loc.world_value(side.key);
    let Some(first) = rows.first() else {
        return Err(ctx.at(
            list_at,
            format!(
                "the {} has no rows; `{}` must list one string per {}",
                side.what, side.key, side.line
            ),
        ));
    };
    let width = first.chars().count();
    if width == 0 {
        return Err(ctx.at(
            ctx.loc.item(list_at, 0),
            format!(
                "{} 0 is empty; every row needs at least one {}",
                side.row, side.unit_one
            ),
        ));
    }
    check_side(ctx, list_at, rows, side)?;
    Ok((list_at, width))
}

/// Refuse row `r` (at `row_at`) if its length differs from row 0's `width`.
fn check_width(
    ctx: &Ctx,
    row_at: Option<usize>,
    (r, row): (usize, &str),
    width: usize,
    side: &Side,
) -> Result<(), MapError> {
    let len = row.chars().count();
    if len == width {
        return Ok(());
    }
    Err(ctx.at(
        row_at,
        format!(
            "{} {r} has {len} {} but row 0 has {width}; all rows must have the same length",
            side.row, side.unit
        ),
    ))
}

/// Refuse more than `side.max` rows, or a row of more than `side.max` characters, before any
/// row is looked at cell by cell.
fn check_side(
    ctx: &Ctx,
    list_at: Option<usize>,
    rows: &[String],
    side: &Side,
) -> Result<(), MapError> {
    let max = side.max;
    if rows.len() > max {
        return Err(ctx.at(
            ctx.loc.item(list_at, max).or(list_at),
            format!(
                "the {} has {} {}; the limit is {max}",
                side.what,
                rows.len(),
                side.rows
            ),
        ));
    }
    for (r, row) in rows.iter().enumerate() {
        let len = row.chars().count();
        if len > max {
            return Err(ctx.at(
                ctx.loc.item(list_at, r),
                format!(
                    "{} {r} has {len} {}; the limit is {max}",
                    side.row, side.unit
                ),
            ));
        }
    }
    Ok(())
}

/// Record the map's one start or goal at `(r, c)`, refusing a second one (`what`: "start 'S'").
fn mark_once(
    ctx: &Ctx,
    here: Option<usize>,
    seen: &mut Option<(usize, usize)>,
    (r, c): (usize, usize),
    what: &str,
    noun: &str,
) -> Result<(), MapError> {
    if let Some((r0, c0)) = *seen {
        return Err(ctx.at(
            here,
            format!(
                "a second {what} at Cell({r}, {c}); the first is at Cell({r0}, {c0}) and a map has exactly one {noun}"
            ),
        ));
    }
    *seen = Some((r, c));
    Ok(())
}

/// Check the map's terrain classes: a printable ASCII character that is none of `#`, `.`,
/// `S`, `G` and no other class's, a name (non-empty, no control characters, at most
/// [`limits::MAX_NAME_CHARS`], unique), and a cost in range (see [`limits::check_terrain_cost`]).
fn check_terrain(ctx: &Ctx, specs: &[TerrainSpec]) -> Result<Vec<grid::Terrain>, MapError> {
    let list_at = ctx.loc.world_value("terrain");
    if specs.len() > limits::MAX_TERRAIN_CLASSES {
        return Err(ctx.at(
            ctx.loc
                .item(list_at, limits::MAX_TERRAIN_CLASSES)
                .or(list_at),
            format!(
                "the map has {} terrain classes; the limit is {}",
                specs.len(),
                limits::MAX_TERRAIN_CLASSES
            ),
        ));
    }
    let mut out: Vec<grid::Terrain> = Vec::with_capacity(specs.len());
    for (i, spec) in specs.iter().enumerate() {
        let item = ctx.loc.item(list_at, i);
        let at = |key: &str| ctx.loc.value_in(item, key).or(item);
        let ch = spec.char;
        check_class_char(ctx, at("char"), i, ch, &out)?;
        let name = spec.name.as_str();
        check_class_name(ctx, at("name"), i, name, &out)?;
        let Some(cost) = spec.cost else {
            return Err(ctx.at(
                item,
                format!("terrain class {i} ({name:?}) has no cost; write `cost: 4.0`, the cost of entering one of its cells"),
            ));
        };
        if let Err(why) = limits::check_terrain_cost(cost) {
            return Err(ctx.at(at("cost"), format!("terrain class {i} ({name:?}): {why}")));
        }
        out.push(grid::Terrain {
            ch,
            name: name.to_string(),
            cost,
        });
    }
    Ok(out)
}

/// Terrain class `i`'s character `ch` (at `at`): printable ASCII, not the legend's, and not one
/// of the classes before it (`earlier`).
fn check_class_char(
    ctx: &Ctx,
    at: Option<usize>,
    i: usize,
    ch: char,
    earlier: &[grid::Terrain],
) -> Result<(), MapError> {
    if matches!(ch, '#' | '.' | 'S' | 'G') {
        return Err(ctx.at(
            at,
            format!(
                "terrain class {i} uses the character {ch:?}, which the legend keeps for itself ({GRID_LEGEND}); choose another"
            ),
        ));
    }
    if !ch.is_ascii_graphic() {
        return Err(ctx.at(
            at,
            format!(
                "terrain class {i} uses the character {ch:?}; a class character must be a printable ASCII character other than a space"
            ),
        ));
    }
    if let Some(j) = earlier.iter().position(|t| t.ch == ch) {
        return Err(ctx.at(
            at,
            format!("terrain class {i} uses the character {ch:?}, as terrain class {j} does; each class needs its own"),
        ));
    }
    Ok(())
}

/// Terrain class `i`'s name (at `at`): not empty, no control or hidden format characters, at
/// most [`limits::MAX_NAME_CHARS`], and not one of the classes before it (`earlier`).
fn check_class_name(
    ctx: &Ctx,
    at: Option<usize>,
    i: usize,
    name: &str,
    earlier: &[grid::Terrain],
) -> Result<(), MapError> {
    if name.trim().is_empty() {
        return Err(ctx.at(at, format!("terrain class {i} has an empty name")));
    }
    if let Some(c) = name.chars().find(|c| c.is_control()) {
        return Err(ctx.at(
            at,
            format!(
                "the name of terrain class {i} contains the control character U+{:04X}; control characters are not allowed in it",
                u32::from(c)
            ),
        ));
    }
    if let Some((k, why)) = limits::hidden_format_in(name) {
        return Err(ctx.at(
            ctx.loc.char_in_string(at, k).or(at),
            format!("the name of terrain class {i} {why}"),
        ));
    }
    let n = name.chars().count();
    if n > limits::MAX_NAME_CHARS {
        return Err(ctx.at(
            at,
            format!(
                "the name of terrain class {i} has {n} characters; the limit is {}",
                limits::MAX_NAME_CHARS
            ),
        ));
    }
    if let Some(j) = earlier.iter().position(|t| t.name == name) {
        return Err(ctx.at(
            at,
            format!(
                "terrain class {i} is named {name:?}, as terrain class {j} is; names must differ"
            ),
        ));
    }
    Ok(())
}

/// The legend of a grid's cells with its terrain classes, as written in error messages.
fn legend(terrains: &[grid::Terrain]) -> String {
    let mut out = GRID_LEGEND.to_string();
    for t in terrains {
        out.push_str(&format!(", {:?} {}", t.ch, t.name));
    }
    out
}

/// Build the grid world of `cells`: one `S`, one `G`, rectangular, known characters only
/// (the legend's and the terrain classes').
pub(super) fn build_grid(
    ctx: &Ctx,
    cells: &[String],
    terrain: &[TerrainSpec],
) -> Result<Built, MapError> {
    let terrains = check_terrain(ctx, terrain)?;
    let (cells_at, width) = check_rows(ctx, cells, &GRID_SIDE)?;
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
                class if terrains.iter().any(|t| t.ch == class) => {}
                'S' => {
                    mark_once(ctx, here(), &mut start, (r, c), "start 'S'", "start")?;
                    start_at = here();
                }
                'G' => mark_once(ctx, here(), &mut goal, (r, c), "goal 'G'", "goal")?,
                other => {
                    return Err(ctx.at(
                        here(),
                        format!(
                            "unknown cell character {other:?} in row {r}, column {c}; the legend is {}",
                            legend(&terrains)
                        ),
                    ));
                }
            }
        }
        check_width(ctx, row_at, (r, row), width, &GRID_SIDE)?;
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
    let (mdp, layout) = grid::build_terrain(&rows, &terrains);
    Ok(Built {
        mdp,
        layout: Geometry::Grid(layout),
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

/// Build the parking lot of `spec`: the car, step, tolerance and raster in range, the start
/// and target poses free, and the target reachable from the start.
pub(super) fn build_parking(ctx: &Ctx, spec: &ParkingSpec) -> Result<Built, MapError> {
    let ParkingSpec {
        car,
        step,
        start,
        target,
        tolerance,
        ref raster,
    } = *spec;
    check_parking_numbers(ctx, spec)?;
    let (pixels, width) = read_raster(ctx, raster)?;
    let height = raster.len();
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
    let (mdp, layout) = ParkingLayout::new(pixels, width, height, car, step, target, tolerance)
        .and_then(|layout| parking::build(layout, start))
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
        layout: Geometry::Parking(layout),
        start_at,
        start_label: pose_label(start),
    })
}

/// The car's size, the step and the tolerance in range, and the start and target headings
/// quarter turns.
fn check_parking_numbers(ctx: &Ctx, spec: &ParkingSpec) -> Result<(), MapError> {
    let ParkingSpec {
        car,
        step,
        start,
        target,
        tolerance,
        ..
    } = *spec;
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
    Ok(())
}

/// The raster's pixels, row after row, and its width: rectangular, known characters only.
fn read_raster(ctx: &Ctx, raster: &[String]) -> Result<(Vec<u8>, usize), MapError> {
    let (raster_at, width) = check_rows(ctx, raster, &RASTER_SIDE)?;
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
        check_width(ctx, row_at, (y, row), width, &RASTER_SIDE)?;
        pixels.extend_from_slice(row.as_bytes());
    }
    Ok((pixels, width))
}
