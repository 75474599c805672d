//! Screen layout and the one mapping between terminal cells and world cells or pixels, used by
//! rendering and by mouse input alike.

use crate::world::{Geometry, StateId, World};
use ratatui::layout::Rect;

/// Rows of the title bar.
pub const TITLE_ROWS: u16 = 1;
/// Rows of the status bar.
pub const STATUS_ROWS: u16 = 2;
/// Columns of the side panel (task, training, chart).
pub const SIDE_COLS: u16 = 36;
/// The coarsest parking-lot scale (pixels per terminal column) still readable.
pub const MAX_PARKING_SCALE: usize = 8;

/// Where each panel goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Panes {
    /// The title bar.
    pub title: Rect,
    /// The world view, with its border.
    pub world: Rect,
    /// The side panel.
    pub side: Rect,
    /// The status bar.
    pub status: Rect,
}

/// How the world is drawn inside the world view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ViewKind {
    /// A grid: two terminal columns and one row per cell.
    Grid {
        /// Grid rows.
        rows: usize,
        /// Grid columns.
        cols: usize,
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

/// The size (columns, rows) the world needs at `scale` (1 for grids), without border.
fn world_size(world: &World, scale: usize) -> (usize, usize) {
    match &world.layout {
        Geometry::Grid(g) => (2 * g.cols, g.rows),
        Geometry::Parking(p) => (p.width.div_ceil(scale), p.height.div_ceil(2 * scale)),
    }
}

/// The smallest terminal (columns, rows) that shows `world` at all.
pub fn min_size(world: &World) -> (u16, u16) {
    let scale = match world.layout {
        Geometry::Grid(_) => 1,
        Geometry::Parking(_) => MAX_PARKING_SCALE,
    };
    let (w, h) = world_size(world, scale);
    (
        (w as u16).saturating_add(2 + SIDE_COLS),
        (h as u16).saturating_add(2 + TITLE_ROWS + STATUS_ROWS),
    )
}

/// Lay out the screen for `world` in `area`, or `None` if it is too small for the map.
pub fn view_geometry(world: &World, area: Rect) -> Option<ViewGeom> {
    let (min_w, min_h) = min_size(world);
    if area.width < min_w || area.height < min_h {
        return None;
    }
    let main_h = area.height - TITLE_ROWS - STATUS_ROWS;
    let avail_w = (area.width - SIDE_COLS - 2) as usize;
    let avail_h = (main_h - 2) as usize;
    let (kind, (w, h)) = match &world.layout {
        Geometry::Grid(g) => (
            ViewKind::Grid {
                rows: g.rows,
                cols: g.cols,
            },
            world_size(world, 1),
        ),
        Geometry::Parking(p) => {
            let scale = (1..=MAX_PARKING_SCALE).find(|&s| {
                let (w, h) = world_size(world, s);
                w <= avail_w && h <= avail_h
            })?;
            (
                ViewKind::Parking {
                    scale,
                    width: p.width,
                    height: p.height,
                },
                world_size(world, scale),
            )
        }
    };
    let world_rect = Rect::new(area.x, area.y + TITLE_ROWS, w as u16 + 2, h as u16 + 2);
    let side_x = world_rect.right();
    let panes = Panes {
        title: Rect::new(area.x, area.y, area.width, TITLE_ROWS),
        world: world_rect,
        side: Rect::new(side_x, area.y + TITLE_ROWS, area.right() - side_x, main_h),
        status: Rect::new(area.x, area.bottom() - STATUS_ROWS, area.width, STATUS_ROWS),
    };
    let inner = Rect::new(world_rect.x + 1, world_rect.y + 1, w as u16, h as u16);
    Some(ViewGeom { panes, inner, kind })
}

impl ViewGeom {
    /// The grid cell `(row, col)` under terminal cell `(x, y)`.
    pub fn cell_at(&self, x: u16, y: u16) -> Option<(usize, usize)> {
        let ViewKind::Grid { rows, cols } = self.kind else {
            return None;
        };
        if !self.inner.contains((x, y).into()) {
            return None;
        }
        let (r, c) = (
            (y - self.inner.y) as usize,
            ((x - self.inner.x) / 2) as usize,
        );
        (r < rows && c < cols).then_some((r, c))
    }

    /// The terminal cell of the left half of grid cell `(row, col)`.
    pub fn screen_of_cell(&self, r: usize, c: usize) -> (u16, u16) {
        (self.inner.x + 2 * c as u16, self.inner.y + r as u16)
    }

    /// The raster pixel at the middle of terminal cell `(x, y)` (parking).
    pub fn pixel_at(&self, x: u16, y: u16) -> Option<(i32, i32)> {
        let ViewKind::Parking { scale, .. } = self.kind else {
            return None;
        };
        if !self.inner.contains((x, y).into()) {
            return None;
        }
        let s = scale as i32;
        let cx = i32::from(x - self.inner.x);
        let cy = i32::from(y - self.inner.y);
        Some((cx * s + s / 2, cy * 2 * s + s))
    }

    /// The terminal cell and half (true = upper) showing raster pixel `(px, py)` (parking).
    pub fn screen_of_pixel(&self, px: f32, py: f32) -> Option<(u16, u16, bool)> {
        let ViewKind::Parking { scale, .. } = self.kind else {
            return None;
        };
        if px < 0.0 || py < 0.0 {
            return None;
        }
        let s = scale as f32;
        let (cx, sub) = ((px / s) as u16, (py / s) as u16);
        let (x, y) = (self.inner.x + cx, self.inner.y + sub / 2);
        (x < self.inner.right() && y < self.inner.bottom()).then_some((x, y, sub % 2 == 0))
    }

    /// The state under terminal cell `(x, y)`: the free grid cell there, or for the parking lot
    /// the pose with the heading of `like` whose car centre is nearest the pixel there.
    pub fn state_at(&self, world: &World, x: u16, y: u16, like: StateId) -> Option<StateId> {
        match &world.layout {
            Geometry::Grid(g) => {
                let (r, c) = self.cell_at(x, y)?;
                g.state_at_cell(r, c)
            }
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
