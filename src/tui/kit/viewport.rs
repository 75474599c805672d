//! The one mapping between terminal cells and a world's grid cells or pixels, for both screens
//! (teach's world view and the editor's map), plain maths without drawing so a model may map the
//! mouse with it and the view draw with the same answer: [`Viewport`] (where a cell or pixel is,
//! what is under the mouse), the least terminal a picture needs (`min_size`), and the unit
//! steps of a line between two grid cells ([`line_steps`], a fast drag's gaps filled).

use super::layout::{STATUS_ROWS, TITLE_ROWS};
use ratatui::layout::Rect;

/// How a world is drawn inside its drawing area.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Picture {
    /// A grid: each cell `cw` columns by `ch` rows; a grid larger than the area shows the
    /// window of `vis_rows` x `vis_cols` cells from `(r0, c0)` (teach shows it whole).
    Grid {
        /// Grid rows.
        rows: usize,
        /// Grid columns (the longest row).
        cols: usize,
        /// Terminal columns per cell.
        cw: u16,
        /// Terminal rows per cell.
        ch: u16,
        /// The first row shown.
        r0: usize,
        /// The first column shown.
        c0: usize,
        /// Rows shown.
        vis_rows: usize,
        /// Columns shown.
        vis_cols: usize,
    },
    /// The parking lot: `scale` raster pixels per column and per half row.
    Parking {
        /// Pixels per terminal column.
        scale: usize,
    },
}

/// A picture placed in the terminal: its drawing area (inside the border) and how it is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Viewport {
    /// The drawing area.
    pub inner: Rect,
    /// Grid or parking.
    pub picture: Picture,
}

impl Viewport {
    /// The grid cell `(row, col)` under terminal cell `(x, y)`.
    pub fn cell_at(&self, x: u16, y: u16) -> Option<(usize, usize)> {
        let Picture::Grid {
            rows,
            cols,
            cw,
            ch,
            r0,
            c0,
            ..
        } = self.picture
        else {
            return None;
        };
        if !self.inner.contains((x, y).into()) {
            return None;
        }
        let r = r0 + usize::from((y - self.inner.y) / ch.max(1));
        let c = c0 + usize::from((x - self.inner.x) / cw.max(1));
        (r < rows && c < cols).then_some((r, c))
    }

    /// The raster pixel at the middle of terminal cell `(x, y)` (parking).
    pub fn pixel_at(&self, x: u16, y: u16) -> Option<(i32, i32)> {
        let Picture::Parking { scale } = self.picture else {
            return None;
        };
        if !self.inner.contains((x, y).into()) {
            return None;
        }
        let s = scale as i32;
        let (cx, cy) = (i32::from(x - self.inner.x), i32::from(y - self.inner.y));
        Some((cx * s + s / 2, cy * 2 * s + s))
    }

    /// The top-left terminal cell of grid cell `(r, c)`, if it is in the window shown.
    pub fn screen_of_cell(&self, r: usize, c: usize) -> Option<(u16, u16)> {
        let Picture::Grid {
            cw,
            ch,
            r0,
            c0,
            vis_rows,
            vis_cols,
            ..
        } = self.picture
        else {
            return None;
        };
        let (r, c) = (r.checked_sub(r0)?, c.checked_sub(c0)?);
        if r >= vis_rows || c >= vis_cols {
            return None;
        }
        let x = u16::try_from(c)
            .ok()?
            .checked_mul(cw)?
            .checked_add(self.inner.x)?;
        let y = u16::try_from(r)
            .ok()?
            .checked_mul(ch)?
            .checked_add(self.inner.y)?;
        Some((x, y))
    }

    /// The terminal cell and half (true = upper) showing raster pixel `(px, py)` (parking).
    pub fn screen_of_pixel(&self, px: f32, py: f32) -> Option<(u16, u16, bool)> {
        let Picture::Parking { scale } = self.picture else {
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
}

/// The least terminal (columns, rows) that shows a picture of `picture` (columns, rows) with
/// its border, a side panel of `side_cols` beside it, the title bar and the status bar.
pub(crate) fn min_size(picture: (usize, usize), side_cols: u16) -> (u16, u16) {
    let w = u16::try_from(picture.0).unwrap_or(u16::MAX);
    let h = u16::try_from(picture.1).unwrap_or(u16::MAX);
    (
        w.saturating_add(2).saturating_add(side_cols),
        h.saturating_add(2 + TITLE_ROWS + STATUS_ROWS),
    )
}

/// The unit steps of a 4-connected line from `a` to `b` (diagonal moves split in two).
pub fn line_steps(a: (i64, i64), b: (i64, i64)) -> Vec<(i64, i64)> {
    let (dr, dc) = (b.0 - a.0, b.1 - a.1);
    let (nr, nc) = (dr.abs(), dc.abs());
    let (sr, sc) = (dr.signum(), dc.signum());
    let mut out = Vec::with_capacity((nr + nc) as usize);
    let (mut ir, mut ic) = (0, 0);
    while ir < nr || ic < nc {
        // Step along the axis that lags behind the straight line from a to b.
        if ic >= nc || (ir < nr && (2 * ir + 1) * nc < (2 * ic + 1) * nr) {
            out.push((sr, 0));
            ir += 1;
        } else {
            out.push((0, sc));
            ic += 1;
        }
    }
    out
}
