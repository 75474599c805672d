//! The grid maths both screens' models share, plain and without drawing: the unit steps of a
//! line between two grid cells (a fast drag's gaps filled, in teach's drawing and the editor's
//! painting alike).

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
