//! The editor's screen layout: where the title, the map, the side panel and the status bar go
//! for one terminal size, with the map's [`Viewport`] (the toolkit's one mapping between
//! terminal cells and map cells or pixels, which rendering and mouse input share, so the model
//! never reads the view).

use super::doc::{DocWorld, MapDoc};
use crate::tui::kit::layout::{STATUS_ROWS, TITLE_ROWS};
use crate::tui::kit::viewport::{self, Picture, Viewport};
use ratatui::layout::Rect;

/// Columns of the side panel.
const SIDE_COLS: u16 = 34;
/// The largest grid cell, in terminal rows (its width is twice that).
const MAX_CELL_ROWS: u16 = 3;
/// The coarsest parking scale (raster pixels per terminal column).
const MAX_SCALE: usize = 16;
/// Where everything goes on one terminal size.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Geom {
    /// The title bar.
    pub title: Rect,
    /// The map with its border.
    pub map: Rect,
    /// The map's drawing area inside the border, and how the map is drawn there.
    pub view: Viewport,
    /// The side panel.
    pub side: Rect,
    /// The status bar.
    pub status: Rect,
}

/// The raster's (width, height) in pixels.
pub(super) fn raster_size(raster: &[String]) -> (usize, usize) {
    (raster.first().map_or(0, String::len), raster.len())
}

/// The fewest grid cells each way the window onto a large grid shows.
const MIN_WINDOW: usize = 8;

/// The terminal size below which the editor shows only a "too small" message (a grid larger
/// than the terminal scrolls, so it needs room for a window of `MIN_WINDOW` cells).
pub(crate) fn min_size(doc: &MapDoc) -> (u16, u16) {
    let (w, h) = match &doc.world {
        DocWorld::Grid { .. } => {
            let (rows, cols) = doc.grid_size();
            (cols.min(MIN_WINDOW), rows.min(MIN_WINDOW))
        }
        DocWorld::Parking(spec) => {
            let (w, h) = raster_size(&spec.raster);
            (w.div_ceil(MAX_SCALE), h.div_ceil(2 * MAX_SCALE))
        }
    };
    viewport::min_size((w.max(MIN_WINDOW), h.max(MIN_WINDOW)), SIDE_COLS)
}

/// The first cell of a window of `vis` cells onto `n`, as near `want` as fits.
fn window_start(want: usize, vis: usize, n: usize) -> usize {
    want.min(n.saturating_sub(vis))
}

/// Lay out the editor for `doc` in `area` with a status bar of `status` rows (at least
/// `STATUS_ROWS`, and no more than the map's least size leaves), or `None` when the area is
/// too small for it; a grid larger than the area shows a window whose top-left cell is as near
/// `offset` as fits.
pub fn layout(area: Rect, doc: &MapDoc, offset: (usize, usize), status: u16) -> Option<Geom> {
    let (min_w, min_h) = min_size(doc);
    if area.width < min_w || area.height < min_h {
        return None;
    }
    let status = status.clamp(STATUS_ROWS, STATUS_ROWS + (area.height - min_h));
    let avail_w = usize::from(area.width - SIDE_COLS - 2);
    let avail_h = usize::from(area.height - TITLE_ROWS - status - 2);
    let (kind, w, h) = match &doc.world {
        DocWorld::Grid { .. } => {
            let (rows, cols) = doc.grid_size();
            let fits = |cw: usize, ch: usize| cw * cols <= avail_w && ch * rows <= avail_h;
            let whole = (1..=MAX_CELL_ROWS as usize)
                .rev()
                .map(|k| (2 * k, k))
                .chain([(1, 1)])
                .find(|&(cw, ch)| fits(cw, ch));
            let (cw, ch, vis_rows, vis_cols) = match whole {
                Some((cw, ch)) => (cw, ch, rows, cols),
                // Too large: a window of square-looking cells (narrow ones in a narrow area).
                None => {
                    let cw = if avail_w / 2 >= MIN_WINDOW.min(cols) {
                        2
                    } else {
                        1
                    };
                    (cw, 1, rows.min(avail_h), cols.min(avail_w / cw))
                }
            };
            (
                Picture::Grid {
                    rows,
                    cols,
                    cw: cw as u16,
                    ch: ch as u16,
                    r0: window_start(offset.0, vis_rows, rows),
                    c0: window_start(offset.1, vis_cols, cols),
                    vis_rows,
                    vis_cols,
                },
                cw * vis_cols,
                ch * vis_rows,
            )
        }
        DocWorld::Parking(spec) => {
            let (pw, ph) = raster_size(&spec.raster);
            let scale = (1..=MAX_SCALE)
                .find(|&s| pw.div_ceil(s) <= avail_w && ph.div_ceil(2 * s) <= avail_h)?;
            (
                Picture::Parking { scale },
                pw.div_ceil(scale),
                ph.div_ceil(2 * scale),
            )
        }
    };
    // Fit by construction; the conversions cannot fail, but never panic if they did.
    let (w, h) = (u16::try_from(w).ok()?, u16::try_from(h).ok()?);
    let main_h = area.height - TITLE_ROWS - status;
    let map = Rect::new(area.x, area.y + TITLE_ROWS, w + 2, h + 2);
    Some(Geom {
        title: Rect::new(area.x, area.y, area.width, TITLE_ROWS),
        map,
        view: Viewport {
            inner: Rect::new(map.x + 1, map.y + 1, w, h),
            picture: kind,
        },
        side: Rect::new(map.right(), map.y, area.right() - map.right(), main_h),
        status: Rect::new(area.x, area.bottom() - status, area.width, status),
    })
}

/// The window offset that keeps `cursor` in view, moving `offset` as little as it can (so a
/// drag does not scroll under the mouse); `offset` itself when the whole grid is shown.
pub fn follow(
    area: Rect,
    doc: &MapDoc,
    offset: (usize, usize),
    cursor: (usize, usize),
    status: u16,
) -> (usize, usize) {
    let Some(Geom {
        view:
            Viewport {
                picture:
                    Picture::Grid {
                        r0,
                        c0,
                        vis_rows,
                        vis_cols,
                        ..
                    },
                ..
            },
        ..
    }) = layout(area, doc, offset, status)
    else {
        return offset;
    };
    let keep = |start: usize, vis: usize, at: usize| {
        if at < start {
            at
        } else if at >= start + vis {
            at + 1 - vis.max(1)
        } else {
            start
        }
    };
    (keep(r0, vis_rows, cursor.0), keep(c0, vis_cols, cursor.1))
}
