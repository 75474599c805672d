//! The parking lot's pixel canvas, shared by teach and the editor: the raster at half-block
//! resolution with the marks over it, drawn in colour or, under `NO_COLOR`, in glyphs.

use super::theme::{theme, Lot};
use ratatui::buffer::Buffer;
use ratatui::layout::Rect;
use ratatui::style::{Color, Modifier};

/// What one sub-pixel shows, so a mono terminal can draw it as a glyph.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Px {
    /// Bare asphalt (where a heat map may show).
    Asphalt,
    /// Yellow paint (the centre line).
    Paint,
    /// A parked car.
    Parked,
    /// A white line.
    Line,
    /// The heat map's colour of the reward there.
    Heat(Color),
    /// The target bay's outline.
    Goal,
    /// The start's outline (the editor).
    Start,
    /// A path's dot: its colour, and its glyph without colour.
    Path(Color, &'static str),
    /// A star's car outline.
    Star,
    /// The car (the cursor, the agent).
    Car,
}

impl Px {
    /// The sub-pixel's colour on a colour terminal, in the lot's inks.
    fn color(self, lot: &Lot) -> Color {
        match self {
            Px::Asphalt => lot.asphalt,
            Px::Paint => lot.paint,
            Px::Parked => lot.parked,
            Px::Line => lot.line,
            Px::Heat(c) | Px::Path(c, _) => c,
            Px::Goal => lot.goal,
            Px::Start => lot.start,
            Px::Star => lot.star,
            Px::Car => lot.car,
        }
    }

    /// Without colour: which of a cell's two sub-pixels shows (the higher rank), and as what.
    fn glyph(self) -> (u8, &'static str) {
        match self {
            Px::Asphalt | Px::Heat(_) => (0, " "),
            Px::Paint => (1, "░"),
            Px::Parked => (2, "▒"),
            Px::Line => (3, "█"),
            Px::Start => (4, "○"),
            Px::Goal => (5, "G"),
            Px::Path(_, g) => (6, g),
            Px::Star => (7, "★"),
            Px::Car => (8, "@"),
        }
    }
}

/// A pixel canvas at half-block resolution: `w` columns by `h` half rows, each sub-pixel
/// `scale` raster pixels square.
pub(crate) struct Canvas {
    w: usize,
    h: usize,
    scale: usize,
    px: Vec<Px>,
}

impl Canvas {
    /// The lot of raster `rows` (`#` line, `C` parked car, `y` paint) on a `w` x `h` canvas; a
    /// sub-pixel shows the strongest of its raster pixels: a line over a car, a car over paint.
    pub fn lot<R: AsRef<[u8]>>(w: usize, h: usize, scale: usize, rows: &[R]) -> Canvas {
        let mut px = vec![Px::Asphalt; w * h];
        for by in 0..h {
            for bx in 0..w {
                let mut best = 0u8;
                for row in rows.iter().skip(by * scale).take(scale) {
                    for &b in row.as_ref().iter().skip(bx * scale).take(scale) {
                        best = best.max(match b {
                            b'#' => 3,
                            b'C' => 2,
                            b'y' => 1,
                            _ => 0,
                        });
                    }
                }
                px[by * w + bx] = match best {
                    3 => Px::Line,
                    2 => Px::Parked,
                    1 => Px::Paint,
                    _ => Px::Asphalt,
                };
            }
        }
        Canvas { w, h, scale, px }
    }

    /// The sub-pixels in row order (`w` per half row).
    pub(crate) fn pixels_mut(&mut self) -> &mut [Px] {
        &mut self.px
    }

    fn set(&mut self, x: usize, y: usize, p: Px) {
        if x < self.w && y < self.h {
            self.px[y * self.w + x] = p;
        }
    }

    /// Mark the sub-pixel holding raster pixel `(px, py)`.
    pub fn dot(&mut self, px: f32, py: f32, p: Px) {
        if px >= 0.0 && py >= 0.0 {
            let s = self.scale as f32;
            self.set((px / s) as usize, (py / s) as usize, p);
        }
    }

    /// Mark the sub-pixels covering the raster rectangle `[x0, x1] x [y0, y1]` (its border only
    /// when `outline`).
    pub fn rect(&mut self, (x0, y0, x1, y1): (i32, i32, i32, i32), p: Px, outline: bool) {
        let s = self.scale as i32;
        let (a, b, e, f) = (x0.max(0) / s, y0.max(0) / s, x1.max(0) / s, y1.max(0) / s);
        for y in b..=f {
            for x in a..=e {
                if !outline || x == a || x == e || y == b || y == f {
                    self.set(x as usize, y as usize, p);
                }
            }
        }
    }

    /// Draw the canvas into `inner`: half blocks in colour (the upper sub-pixel the
    /// foreground of '▀', the lower its background), or the stronger sub-pixel's glyph when the
    /// theme has no colour.
    pub fn draw(&self, inner: Rect, buf: &mut Buffer) {
        let t = theme();
        for cy in 0..usize::from(inner.height) {
            for cx in 0..self.w {
                let (Ok(dx), Ok(dy)) = (u16::try_from(cx), u16::try_from(cy)) else {
                    continue;
                };
                let (Some(&top), Some(&bottom)) = (
                    self.px.get(2 * cy * self.w + cx),
                    self.px.get((2 * cy + 1) * self.w + cx),
                ) else {
                    continue;
                };
                let Some(cell) = buf.cell_mut((inner.x + dx, inner.y + dy)) else {
                    continue;
                };
                if t.mono {
                    let shown = if bottom.glyph().0 > top.glyph().0 {
                        bottom
                    } else {
                        top
                    };
                    cell.set_symbol(shown.glyph().1);
                    cell.set_fg(Color::Reset);
                    cell.set_bg(Color::Reset);
                    // The marks a person looks for stand out by weight.
                    if matches!(shown, Px::Star | Px::Car) {
                        cell.modifier.insert(Modifier::BOLD);
                    }
                } else {
                    cell.set_symbol("▀");
                    cell.set_fg(top.color(&t.lot));
                    cell.set_bg(bottom.color(&t.lot));
                }
            }
        }
    }
}
