//! Where each state's window lies on a layer's map ([`Windows`]): the plan every window op
//! reads its windows through.

use candle_core::Layout;

/// One stretch of a window row inside the map: window position `q`, map position `p`, `len`
/// cells.
#[derive(Debug, Clone, Copy)]
pub(super) struct Run {
    pub q: usize,
    pub p: usize,
    pub len: usize,
}

/// Where each state's `k x k` window lies on one layer's `h x w` output map, and which row of a
/// delta tensor holds it.
#[derive(Debug)]
pub struct Windows {
    h: usize,
    w: usize,
    pub(super) k: usize,
    /// The runs of every state, state `s`'s at `starts[s]..starts[s + 1]`.
    runs: Vec<Run>,
    starts: Vec<usize>,
    /// Each state's window in the delta (`None`: state `s` reads window `s`).
    source: Option<Vec<u32>>,
    /// Windows in the delta.
    pub(super) sources: usize,
}

impl Windows {
    /// Windows of side `k` starting at `origins` (row, column; they may overhang the map) on an
    /// `h x w` map; state `s` reads delta window `source[s]` of `sources` (or `s` of
    /// `origins.len()`). `None` if a source is out of range or the lengths disagree.
    pub fn new(
        (h, w): (usize, usize),
        k: usize,
        origins: &[(i64, i64)],
        source: Option<(Vec<u32>, usize)>,
    ) -> Option<Self> {
        let n = origins.len();
        if let Some((src, m)) = &source {
            if src.len() != n || src.iter().any(|&r| r as usize >= *m) {
                return None;
            }
        }
        let mut runs = Vec::new();
        let mut starts = Vec::with_capacity(n + 1);
        starts.push(0);
        let (hi, wi, ki) = (h as i64, w as i64, k as i64);
        for &(r0, c0) in origins {
            // Columns j with 0 <= c0 + j < w.
            let (j0, j1) = ((-c0).max(0), (wi - c0).min(ki));
            for i in 0..ki {
                let y = r0 + i;
                if j1 > j0 && (0..hi).contains(&y) {
                    runs.push(Run {
                        q: (i * ki + j0) as usize,
                        p: (y * wi + c0 + j0) as usize,
                        len: (j1 - j0) as usize,
                    });
                }
            }
            starts.push(runs.len());
        }
        let (source, sources) = match source {
            Some((s, m)) => (Some(s), m),
            None => (None, n),
        };
        Some(Windows {
            h,
            w,
            k,
            runs,
            starts,
            source,
            sources,
        })
    }

    /// States.
    pub fn n(&self) -> usize {
        self.starts.len() - 1
    }

    /// Window side.
    pub fn k(&self) -> usize {
        self.k
    }

    /// Cells of the map.
    pub(super) fn plane(&self) -> usize {
        self.h * self.w
    }

    /// State `s`'s runs.
    pub(super) fn runs(&self, s: usize) -> &[Run] {
        &self.runs[self.starts[s]..self.starts[s + 1]]
    }

    /// The delta window state `s` reads.
    pub(super) fn src(&self, s: usize) -> usize {
        self.source.as_ref().map_or(s, |v| v[s] as usize)
    }

    /// Check `map` `[h * w, c]` and a delta `[sources * k * k, c]`; give `c`.
    pub(super) fn check(
        &self,
        map: &Layout,
        delta: &Layout,
        what: &str,
    ) -> candle_core::Result<usize> {
        let (p, c) = map.shape().dims2()?;
        let (r, c2) = delta.shape().dims2()?;
        if c == 0 || p != self.plane() || c2 != c || r != self.sources * self.k * self.k {
            candle_core::bail!(
                "{what}: map [{p}, {c}] and delta [{r}, {c2}] do not fit {} windows of {} on {}x{}",
                self.sources,
                self.k,
                self.h,
                self.w
            );
        }
        Ok(c)
    }
}
