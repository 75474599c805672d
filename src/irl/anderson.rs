//! Anderson acceleration of Gauss-Seidel sweeps for the linear systems of the planner.

/// Anderson acceleration (type II, Walker and Ni 2011) of a fixed-point map `x -> g(x)`, here
/// a forward and a backward Gauss-Seidel sweep: the next input is the output minus the
/// combination of the last `depth` output differences whose residual differences best cancel
/// the current residual `g(x) - x` (least squares). On a linear map this is GMRES in disguise,
/// so slowly decaying modes that take plain sweeps hundreds of passes are gone in tens.
#[derive(Debug, Clone)]
pub(crate) struct Anderson {
    depth: usize,
    /// Residual differences `f_k - f_{k-1}` and output differences, ring buffers of `depth`.
    df: Vec<Vec<f64>>,
    dg: Vec<Vec<f64>>,
    /// `df_i . df_j`, kept up to date one new column at a time.
    gram: Vec<Vec<f64>>,
    head: usize,
    len: usize,
    /// The current and the last residual `g - x`, and the last output `g`.
    f: Vec<f64>,
    f_prev: Vec<f64>,
    g_prev: Vec<f64>,
    have_prev: bool,
}

impl Anderson {
    /// An accelerator remembering `depth` (at least 1) differences. Its vectors are made at
    /// first use, so that a solve pays only for the columns it fills (on grid32, zero-filling
    /// all of them up front took about 2 of the visitation solve's 46 us).
    pub(crate) fn new(depth: usize) -> Self {
        let depth = depth.max(1);
        Anderson {
            depth,
            df: Vec::with_capacity(depth),
            dg: Vec::with_capacity(depth),
            gram: vec![vec![0.0; depth]; depth],
            head: 0,
            len: 0,
            f: Vec::new(),
            f_prev: Vec::new(),
            g_prev: Vec::new(),
            have_prev: false,
        }
    }

    /// Forget the history (the map changed).
    pub(crate) fn reset(&mut self) {
        (self.head, self.len, self.have_prev) = (0, 0, false);
    }

    /// Sweep `x` in place (`sweep(x, first_of_pair)` returns the largest change it made),
    /// extrapolating after each pair, until a sweep changes nothing by more than `tol`, a
    /// change is not finite, or `max_sweeps` sweeps are done; returns the sweeps made. The
    /// stopping rule is the plain sweeps', applied to a plain sweep: the result is as close
    /// to the fixed point as theirs.
    pub(crate) fn solve(
        &mut self,
        x: &mut [f64],
        tol: f64,
        max_sweeps: usize,
        mut sweep: impl FnMut(&mut [f64], bool) -> f64,
    ) -> usize {
        let mut input = x.to_vec();
        let mut sweeps = 0;
        while sweeps < max_sweeps {
            input.copy_from_slice(x);
            for first in [true, false] {
                let change = sweep(x, first);
                sweeps += 1;
                if change <= tol || !change.is_finite() || sweeps >= max_sweeps {
                    return sweeps;
                }
            }
            self.extrapolate(&input, x);
        }
        sweeps
    }

    /// Given the map's input `x` and output `g`, replace `g` by the accelerated next input.
    fn extrapolate(&mut self, x: &[f64], g: &mut [f64]) {
        if !self.have_prev {
            self.f_prev.clear();
            self.f_prev
                .extend(g.iter().zip(x).map(|(&gi, &xi)| gi - xi));
            self.g_prev.clear();
            self.g_prev.extend_from_slice(g);
            self.have_prev = true;
            return;
        }
        let h = self.head;
        if self.df.len() == h {
            self.df.push(Vec::new());
            self.dg.push(Vec::new());
        }
        // f = g - x (kept in f_prev once used), and the new differences.
        self.f.clear();
        self.f.extend(g.iter().zip(x).map(|(&gi, &xi)| gi - xi));
        let (df, dg) = (&mut self.df[h], &mut self.dg[h]);
        df.clear();
        df.extend(self.f.iter().zip(&self.f_prev).map(|(&f, &fp)| f - fp));
        dg.clear();
        dg.extend(g.iter().zip(&self.g_prev).map(|(&gi, &gp)| gi - gp));
        std::mem::swap(&mut self.f, &mut self.f_prev);
        self.g_prev.copy_from_slice(g);
        self.len = (self.len + 1).min(self.depth);
        let k = self.len;
        // The new Gram row and the right-hand side, df_h . df_j and df_j . f.
        let (gram_h, rhs) = dots(&self.df[..k], h, &self.f_prev);
        for (j, &d) in gram_h.iter().enumerate() {
            self.gram[h][j] = d;
            self.gram[j][h] = d;
        }
        self.head = (h + 1) % self.depth;
        // The normal equations, lightly regularised so that nearly parallel columns stay solvable.
        let trace: f64 = (0..k).map(|j| self.gram[j][j]).sum();
        let mut a = vec![vec![0.0; k + 1]; k];
        for ((i, row), &rhs) in a.iter_mut().enumerate().zip(&rhs) {
            row[..k].copy_from_slice(&self.gram[i][..k]);
            row[i] += 1e-12 * trace + f64::MIN_POSITIVE;
            row[k] = rhs;
        }
        let Some(theta) = solve_small(a) else {
            return; // the plain sweep's output stands
        };
        for (t, dg) in theta.iter().zip(&self.dg) {
            for (gi, &d) in g.iter_mut().zip(dg) {
                *gi -= t * d;
            }
        }
    }
}

/// `cols[h] . cols[j]` and `cols[j] . f` for every `j`, in one pass.
///
/// Each sum runs in index order from the `-0.0` that `Iterator::sum` starts from, so the
/// bits are those of separate dot products; a single sum is bound by the latency of its
/// additions, and the `2 k` independent ones overlap (on grid32 this took the fast
/// visitation solve, eight sweeps and three extrapolations, from 44 to 41 us).
fn dots(cols: &[Vec<f64>], h: usize, f: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut gram = vec![-0.0; cols.len()];
    let mut rhs = vec![-0.0; cols.len()];
    // In blocks of four columns, so that the accumulators stay in registers.
    for (block, (gram, rhs)) in cols
        .chunks(4)
        .zip(gram.chunks_mut(4).zip(rhs.chunks_mut(4)))
    {
        let mut acc_g = [-0.0f64; 4];
        let mut acc_r = [-0.0f64; 4];
        let base = &cols[h];
        for (i, (&d, &fi)) in base.iter().zip(f).enumerate() {
            for (j, col) in block.iter().enumerate() {
                let c = col[i];
                acc_g[j] += d * c;
                acc_r[j] += c * fi;
            }
        }
        gram.copy_from_slice(&acc_g[..gram.len()]);
        rhs.copy_from_slice(&acc_r[..rhs.len()]);
    }
    (gram, rhs)
}

/// Gaussian elimination with partial pivoting on an augmented `k x (k + 1)` system; `None`
/// if it is singular or anything is not finite.
fn solve_small(mut a: Vec<Vec<f64>>) -> Option<Vec<f64>> {
    let k = a.len();
    for c in 0..k {
        let p = (c..k).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))?;
        if a[p][c] == 0.0 || !a[p][c].is_finite() {
            return None;
        }
        a.swap(c, p);
        let (top, rest) = a.split_at_mut(c + 1);
        let pivot = &top[c];
        for row in rest {
            let f = row[c] / pivot[c];
            for (x, &p) in row[c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * p;
            }
        }
    }
    let mut x = vec![0.0; k];
    for r in (0..k).rev() {
        let mut v = a[r][k];
        for j in r + 1..k {
            v -= a[r][j] * x[j];
        }
        x[r] = v / a[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn anderson_solves_a_slow_linear_fixed_point_in_far_fewer_sweeps() {
        // x = 0.99 * (average of the neighbours on a ring) + b: plain Jacobi-like sweeps
        // contract by about 0.99 per sweep; the accelerated solve must reach the same point.
        let n = 64;
        let b: Vec<f64> = (0..n).map(|i| ((i * 7) % 5) as f64 - 2.0).collect();
        let sweep = |x: &mut [f64], _: bool| {
            let old = x.to_vec();
            let mut change: f64 = 0.0;
            for i in 0..n {
                let new = 0.99 * 0.5 * (old[(i + n - 1) % n] + old[(i + 1) % n]) + b[i];
                change = change.max((new - x[i]).abs());
                x[i] = new;
            }
            change
        };
        let mut plain = vec![0.0; n];
        let mut plain_sweeps = 0;
        while plain_sweeps < 100_000 {
            plain_sweeps += 1;
            if sweep(&mut plain, true) <= 1e-12 {
                break;
            }
        }
        let mut fast = vec![0.0; n];
        let fast_sweeps = Anderson::new(6).solve(&mut fast, 1e-12, 100_000, sweep);
        let gap = plain
            .iter()
            .zip(&fast)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(gap < 1e-8, "gap {gap:e}");
        assert!(
            fast_sweeps * 5 < plain_sweeps,
            "{fast_sweeps} against {plain_sweeps}"
        );
    }

    /// The extrapolation as separate passes, one per difference, dot product and copy: what
    /// the fused passes replaced, kept to check that they changed no bits.
    struct Separate {
        depth: usize,
        df: Vec<Vec<f64>>,
        dg: Vec<Vec<f64>>,
        gram: Vec<Vec<f64>>,
        head: usize,
        len: usize,
        f: Vec<f64>,
        f_prev: Vec<f64>,
        g_prev: Vec<f64>,
        have_prev: bool,
    }

    fn dot(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| x * y).sum()
    }

    impl Separate {
        fn new(depth: usize, n: usize) -> Self {
            Separate {
                depth,
                df: vec![vec![0.0; n]; depth],
                dg: vec![vec![0.0; n]; depth],
                gram: vec![vec![0.0; depth]; depth],
                head: 0,
                len: 0,
                f: vec![0.0; n],
                f_prev: vec![0.0; n],
                g_prev: vec![0.0; n],
                have_prev: false,
            }
        }

        fn extrapolate(&mut self, x: &[f64], g: &mut [f64]) {
            for ((f, &gi), &xi) in self.f.iter_mut().zip(g.iter()).zip(x) {
                *f = gi - xi;
            }
            if self.have_prev {
                let h = self.head;
                for (((df, dg), (&f, &fp)), (&gi, &gp)) in self.df[h]
                    .iter_mut()
                    .zip(self.dg[h].iter_mut())
                    .zip(self.f.iter().zip(&self.f_prev))
                    .zip(g.iter().zip(&self.g_prev))
                {
                    *df = f - fp;
                    *dg = gi - gp;
                }
                self.len = (self.len + 1).min(self.depth);
                for j in 0..self.len {
                    let d = dot(&self.df[h], &self.df[j]);
                    self.gram[h][j] = d;
                    self.gram[j][h] = d;
                }
                self.head = (h + 1) % self.depth;
            }
            self.f_prev.copy_from_slice(&self.f);
            self.g_prev.copy_from_slice(g);
            self.have_prev = true;
            let k = self.len;
            if k == 0 {
                return;
            }
            // The normal equations, lightly regularised so that nearly parallel columns stay solvable.
            let trace: f64 = (0..k).map(|j| self.gram[j][j]).sum();
            let mut a = vec![vec![0.0; k + 1]; k];
            for (i, row) in a.iter_mut().enumerate() {
                row[..k].copy_from_slice(&self.gram[i][..k]);
                row[i] += 1e-12 * trace + f64::MIN_POSITIVE;
                row[k] = dot(&self.df[i], &self.f);
            }
            let Some(theta) = solve_small(a) else {
                return; // the plain sweep's output stands
            };
            for (t, dg) in theta.iter().zip(&self.dg) {
                for (gi, &d) in g.iter_mut().zip(dg) {
                    *gi -= t * d;
                }
            }
        }
    }

    #[test]
    fn the_fused_extrapolation_equals_separate_passes_bit_for_bit() {
        // Depths 1 to 9 (the planner uses 6), so that the dot products run one, two and three
        // blocks of four columns; 40 extrapolations each, so the ring of differences wraps,
        // with a reset half-way.
        use rand::{Rng, SeedableRng};
        let n = 1001;
        for depth in 1..=9 {
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(depth as u64);
            let mut fused = Anderson::new(depth);
            let mut separate = Separate::new(depth, n);
            let mut x: Vec<f64> = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
            for round in 0..40 {
                // A contraction with a sign change, so differences are signed and shrink.
                let g: Vec<f64> = (x.iter().enumerate())
                    .map(|(i, &v)| {
                        0.9 * v.sin() - 0.05 * x[(i * 7 + 1) % n] + (i as f64).cos() * 0.1
                    })
                    .collect();
                let (mut a, mut b) = (g.clone(), g);
                fused.extrapolate(&x, &mut a);
                separate.extrapolate(&x, &mut b);
                let same = a.iter().zip(&b).all(|(p, q)| p.to_bits() == q.to_bits());
                assert!(same, "depth {depth}, round {round}: the bits moved");
                if round == 20 {
                    fused.reset();
                    (separate.head, separate.len, separate.have_prev) = (0, 0, false);
                }
                x = a;
            }
        }
    }

    #[test]
    fn a_singular_system_is_refused() {
        assert_eq!(
            solve_small(vec![vec![0.0, 0.0, 1.0], vec![0.0, 0.0, 1.0]]),
            None
        );
        assert_eq!(solve_small(vec![vec![2.0, 4.0]]), Some(vec![2.0]));
    }
}
