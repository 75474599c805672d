//! Reward heatmap colours: a viridis-like ramp in RGB, with a 256-colour fallback.

use ratatui::style::Color;

/// Viridis stops (dark purple for low reward to yellow for high).
const STOPS: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];

/// The same ramp in the xterm 256-colour cube, for terminals without truecolor.
pub(crate) const INDEXED: [u8; 10] = [53, 54, 60, 24, 30, 36, 71, 113, 149, 226];

/// The colour of a normalised reward `t` in `[0, 1]` (clamped; NaN counts as 0).
pub fn heat_color(t: f64, truecolor: bool) -> Color {
    let t = if t.is_nan() { 0.0 } else { t.clamp(0.0, 1.0) };
    if !truecolor {
        let i = ((t * INDEXED.len() as f64) as usize).min(INDEXED.len() - 1);
        return Color::Indexed(INDEXED[i]);
    }
    let x = t * (STOPS.len() - 1) as f64;
    let i = (x as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let (a, b) = (STOPS[i], STOPS[i + 1]);
    let mix = |p: u8, q: u8| (f64::from(p) + (f64::from(q) - f64::from(p)) * f).round() as u8;
    Color::Rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Scales rewards to `[0, 1]` by their minimum and maximum (all equal: everything 0.5).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Normaliser {
    lo: f64,
    span: f64,
}

impl Normaliser {
    /// The range of the finite values in `values`.
    pub fn new(values: &[f64]) -> Self {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for &v in values.iter().filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
        if lo > hi {
            (lo, hi) = (0.0, 0.0);
        }
        Normaliser { lo, span: hi - lo }
    }

    /// `v` scaled to `[0, 1]`.
    pub fn at(&self, v: f64) -> f64 {
        if self.span <= f64::EPSILON {
            0.5
        } else {
            (v - self.lo) / self.span
        }
    }
}
