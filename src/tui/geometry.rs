//! Screen layout and the one mapping between terminal cells and world cells or pixels, used by
//! rendering and by mouse input alike. The world takes the space it can: grid cells as large as
//! the terminal allows while looking square (2x1, 4x2, 6x3 ... characters), the parking lot's
//! half-block pixels scaled to fit, with the panels beside or below at the size they need.
//! Plain maths, no drawing: the model ([`crate::tui::app::App::geometry`]) maps the mouse with
//! it and the view ([`crate::tui::ui`]) draws with the same answer, the toolkit's one
//! [`Viewport`] mapping terminal cells to cells and pixels for both screens.

pub(crate) use crate::tui::kit::layout::{STATUS_ROWS, TITLE_ROWS};
use crate::tui::kit::viewport::{self, Picture, Viewport};
use crate::world::{Geometry, StateId, World};
use ratatui::layout::Rect;

/// Columns of the side panel (task, training, chart) when it stands beside the world.
pub(crate) const SIDE_COLS: u16 = 36;
/// Rows of the panels when they stand below the world (task, training and chart side by side).
pub(crate) const BELOW_ROWS: u16 = 14;
/// The coarsest parking-lot scale (pixels per terminal column) still readable.
pub(crate) const MAX_PARKING_SCALE: usize = 8;
/// The largest grid cell scale tried: `2k x k` characters per cell.
pub(crate) const MAX_GRID_SCALE: usize = 12;

/// Where each panel goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Panes {
    /// The title bar.
    pub title: Rect,
    /// The world view, with its border.
    pub world: Rect,
    /// The panels' area (task, training, chart).
    pub side: Rect,
    /// Whether the panels stand below the world (side by side) rather than beside it (stacked).
    pub below: bool,
    /// The status bar.
    pub status: Rect,
}

/// How the world is drawn inside the world view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewKind {
    /// A grid: `2 * scale` terminal columns and `scale` rows per cell.
    Grid {
        /// Grid rows.
        rows: usize,
        /// Grid columns.
        cols: usize,
        /// Terminal rows per cell (columns: twice as many).
        scale: usize,
    },
    /// The parking lot: `scale` pixels per terminal column and two half-block rows of `scale`
    /// pixels per terminal row.
    Parking {
        /// Pixels per terminal column (and per half row).
        scale: usize,
        /// Raster width.
        width: usize,
        /// Raster height.
        height: usize,
    },
}

/// The world view's placement for one terminal size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ViewGeom {
    /// The panels.
    pub panes: Panes,
    /// The drawing area inside the world view's border.
    pub inner: Rect,
    /// Grid or parking.
    pub kind: ViewKind,
}

/// The size (columns, rows) the world needs at `scale`, without border: grids grow with it,
/// the parking lot shrinks (pixels per column).
fn world_size(world: &World, scale: usize) -> (usize, usize) {
    match &world.layout {
        Geometry::Grid(g) => (2 * scale * g.cols, scale * g.rows),
        Geometry::Parking(p) => (p.width.div_ceil(scale), p.height.div_ceil(2 * scale)),
        // Never shown (teach refuses a table world): no picture.
        Geometry::Table(_) => (usize::MAX, usize::MAX),
    }
}

/// The best scale for `world` in `avail` (columns, rows): the largest grid cells, or the finest
/// parking pixels, that fit; `None` if even the smallest picture does not.
fn best_scale(world: &World, avail: (usize, usize)) -> Option<usize> {
    let fits = |s: usize| {
        let (w, h) = world_size(world, s);
        w <= avail.0 && h <= avail.1
    };
    match world.layout {
        Geometry::Grid(_) => (1..=MAX_GRID_SCALE).rev().find(|&s| fits(s)),
        Geometry::Parking(_) => (1..=MAX_PARKING_SCALE).find(|&s| fits(s)),
        Geometry::Table(_) => None,
    }
}

/// How much bigger the picture is at `scale` (to compare layouts: larger is better).
fn picture_area(world: &World, scale: usize) -> usize {
    let (w, h) = world_size(world, scale);
    w * h
}

/// The smallest terminal (columns, rows) that shows `world` at all (with the panels beside).
pub(crate) fn min_size(world: &World) -> (u16, u16) {
    let scale = match world.layout {
        Geometry::Grid(_) | Geometry::Table(_) => 1,
        Geometry::Parking(_) => MAX_PARKING_SCALE,
    };
    viewport::min_size(world_size(world, scale), SIDE_COLS)
}

/// Lay out the screen for `world` in `area` with a status bar of `status` rows (at least
/// [`STATUS_ROWS`]; the fewest when `status` leaves no room for the map), or `None` if it is too
/// small for the map.
///
/// Both placements of the panels are tried (beside the world, below it); the one that shows
/// the world larger wins, beside on a tie. The panels get what the world leaves.
pub(crate) fn view_geometry(world: &World, area: Rect, status: u16) -> Option<ViewGeom> {
    let status = status.max(STATUS_ROWS);
    place(world, area, status).or_else(|| {
        (status > STATUS_ROWS)
            .then(|| place(world, area, STATUS_ROWS))
            .flatten()
    })
}

/// [`view_geometry`] with exactly `status` rows of status bar.
fn place(world: &World, area: Rect, status: u16) -> Option<ViewGeom> {
    if area.width < 4 || area.height < TITLE_ROWS + status + 2 {
        return None;
    }
    let main_h = area.height - TITLE_ROWS - status;
    let beside = (area.width > SIDE_COLS + 2)
        .then(|| {
            let avail = ((area.width - SIDE_COLS - 2) as usize, (main_h - 2) as usize);
            best_scale(world, avail)
        })
        .flatten();
    let below = (main_h > BELOW_ROWS + 2)
        .then(|| {
            let avail = (
                (area.width - 2) as usize,
                (main_h - BELOW_ROWS - 2) as usize,
            );
            best_scale(world, avail)
        })
        .flatten();
    let (scale, below) = match (beside, below) {
        (Some(a), Some(b)) if picture_area(world, b) > picture_area(world, a) => (b, true),
        (Some(a), _) => (a, false),
        (None, Some(b)) => (b, true),
        (None, None) => return None,
    };
    let (w, h) = world_size(world, scale);
    let kind = match &world.layout {
        Geometry::Grid(g) => ViewKind::Grid {
            rows: g.rows,
            cols: g.cols,
            scale,
        },
        Geometry::Parking(p) => ViewKind::Parking {
            scale,
            width: p.width,
            height: p.height,
        },
        Geometry::Table(_) => return None,
    };
    let top = area.y + TITLE_ROWS;
    let (world_rect, side) = if below {
        // Centred across the width, the panels take every row the world leaves.
        let x = area.x + (area.width - w as u16 - 2) / 2;
        let world_rect = Rect::new(x, top, w as u16 + 2, h as u16 + 2);
        let side_y = world_rect.bottom();
        let side = Rect::new(area.x, side_y, area.width, top + main_h - side_y);
        (world_rect, side)
    } else {
        let world_rect = Rect::new(area.x, top, w as u16 + 2, h as u16 + 2);
        let side_x = world_rect.right();
        (
            world_rect,
            Rect::new(side_x, top, area.right() - side_x, main_h),
        )
    };
    let panes = Panes {
        title: Rect::new(area.x, area.y, area.width, TITLE_ROWS),
        world: world_rect,
        side,
        below,
        status: Rect::new(area.x, area.bottom() - status, area.width, status),
    };
    let inner = Rect::new(world_rect.x + 1, world_rect.y + 1, w as u16, h as u16);
    Some(ViewGeom { panes, inner, kind })
}

impl ViewGeom {
    /// The world's [`Viewport`]: its drawing area and how it is drawn there (a grid shown whole).
    pub fn view(&self) -> Viewport {
        let picture = match self.kind {
            ViewKind::Grid { rows, cols, scale } => Picture::Grid {
                rows,
                cols,
                cw: 2 * scale as u16,
                ch: scale as u16,
                r0: 0,
                c0: 0,
                vis_rows: rows,
                vis_cols: cols,
            },
            ViewKind::Parking { scale, .. } => Picture::Parking { scale },
        };
        Viewport {
            inner: self.inner,
            picture,
        }
    }

    /// Terminal (columns, rows) per grid cell; `None` on the parking lot.
    pub fn cell_size(&self) -> Option<(u16, u16)> {
        match self.kind {
            ViewKind::Grid { scale, .. } => Some((2 * scale as u16, scale as u16)),
            ViewKind::Parking { .. } => None,
        }
    }

    /// The grid cell `(row, col)` under terminal cell `(x, y)` (the viewport's answer).
    pub fn cell_at(&self, x: u16, y: u16) -> Option<(usize, usize)> {
        self.view().cell_at(x, y)
    }

    /// The terminal cells grid cell `(row, col)` covers.
    pub fn cell_rect(&self, r: usize, c: usize) -> Rect {
        let (cw, ch) = self.cell_size().unwrap_or((2, 1));
        // The viewport's corner of the cell (a cell off the grid, never asked for, at the
        // drawing area's corner).
        let (x, y) = (self.view().screen_of_cell(r, c)).unwrap_or((self.inner.x, self.inner.y));
        Rect::new(x, y, cw, ch)
    }

    /// Where grid cell `(row, col)`'s two-character label goes: the middle of its cell (the
    /// left of the pair; the right one is the next column).
    pub fn screen_of_cell(&self, r: usize, c: usize) -> (u16, u16) {
        let rect = self.cell_rect(r, c);
        (
            rect.x + (rect.width - 2) / 2,
            rect.y + (rect.height - 1) / 2,
        )
    }

    /// The raster pixel at the middle of terminal cell `(x, y)` (parking; the viewport's answer).
    pub fn pixel_at(&self, x: u16, y: u16) -> Option<(i32, i32)> {
        self.view().pixel_at(x, y)
    }

    /// The terminal cell and half (true = upper) showing raster pixel `(px, py)` (parking; the
    /// viewport's answer).
    pub fn screen_of_pixel(&self, px: f32, py: f32) -> Option<(u16, u16, bool)> {
        self.view().screen_of_pixel(px, py)
    }

    /// The parking poses (any heading) whose car centre is nearest the pixel under terminal
    /// cell `(x, y)`: the nearest, and every other within one terminal column's pixels of it.
    pub fn poses_near(&self, world: &World, x: u16, y: u16) -> Vec<StateId> {
        let (Geometry::Parking(p), ViewKind::Parking { scale, .. }) = (&world.layout, self.kind)
        else {
            return Vec::new();
        };
        let Some((px, py)) = self.pixel_at(x, y) else {
            return Vec::new();
        };
        let dist: Vec<f32> = p
            .poses
            .iter()
            .map(|&pose| {
                let (cx, cy) = p.center(pose);
                ((cx - px as f32).powi(2) + (cy - py as f32).powi(2)).sqrt()
            })
            .collect();
        let Some(best) = dist.iter().copied().reduce(f32::min) else {
            return Vec::new();
        };
        let reach = best + scale as f32;
        (0..dist.len())
            .filter(|&s| dist[s] <= reach)
            .map(|s| s as StateId)
            .collect()
    }

    /// The state under terminal cell `(x, y)`: the free grid cell there, or for the parking lot
    /// the pose with the heading of `like` whose car centre is nearest the pixel there.
    pub fn state_at(&self, world: &World, x: u16, y: u16, like: StateId) -> Option<StateId> {
        match &world.layout {
            Geometry::Grid(g) => {
                let (r, c) = self.cell_at(x, y)?;
                g.state_at_cell(r, c)
            }
            Geometry::Table(_) => None,
            Geometry::Parking(p) => {
                let (px, py) = self.pixel_at(x, y)?;
                let heading = p.pose_of(like)?.heading;
                let mut best: Option<(f32, StateId)> = None;
                for (s, pose) in p.poses.iter().enumerate() {
                    if pose.heading != heading {
                        continue;
                    }
                    let (cx, cy) = p.center(*pose);
                    let d = (cx - px as f32).powi(2) + (cy - py as f32).powi(2);
                    if best.is_none_or(|(bd, _)| d < bd) {
                        best = Some((d, s as StateId));
                    }
                }
                best.map(|(_, s)| s)
            }
        }
    }
}
