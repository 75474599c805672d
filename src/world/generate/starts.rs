//! Drawing a generated world's test starts off the start's route, and training starts beside them.

use super::{Block, Cell};
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

/// The top-right corner block (a quarter of each side, at least 2), and with `bottom_left` the
/// bottom-left one too.
pub(super) fn corners(rows: usize, cols: usize, bottom_left: bool) -> Vec<Block> {
    let (qr, qc) = (rows.div_ceil(4).max(2), cols.div_ceil(4).max(2));
    let mut blocks = vec![(0..qr, cols - qc..cols)];
    if bottom_left {
        blocks.push((rows - qr..rows, 0..qc));
    }
    blocks
}

/// Whether `(r, c)` is at least `d` steps (Manhattan) from every cell of `route`.
fn off_route(route: &[Cell], (r, c): Cell, d: usize) -> bool {
    route
        .iter()
        .all(|&(rr, rc)| r.abs_diff(rr) + c.abs_diff(rc) >= d)
}

/// Test starts and the training starts beside them (after the map's start), in each block:
/// plain cells at least 3 from the start's `route` where the block allows 5, else off it; 3 test
/// starts and 2 training starts a block. With `widen`, a block short of 5 such cells first grows
/// a cell each way (within the grid) until it has them or is the whole grid, and cells another
/// block took are skipped.
pub(super) fn pick(
    cells: &[Vec<u8>],
    goal: Cell,
    route: &[Cell],
    blocks: &[Block],
    widen: bool,
    rng: &mut ChaCha8Rng,
) -> (Vec<Cell>, Vec<Cell>) {
    let (rows, cols) = (cells.len(), cells[0].len());
    let (mut test, mut train) = (Vec::new(), vec![(0, 0)]);
    for (mut rr, mut cc) in blocks.iter().cloned() {
        let (free, mut far) = loop {
            let taken = |p: &Cell| test.contains(p) || train.contains(p);
            let free: Vec<Cell> = rr
                .clone()
                .flat_map(|r| cc.clone().map(move |c| (r, c)))
                .filter(|&(r, c)| cells[r][c] == b'.' && (r, c) != (0, 0) && (r, c) != goal)
                .filter(|p| !taken(p))
                .collect();
            let far: Vec<Cell> = free
                .iter()
                .copied()
                .filter(|&p| off_route(route, p, 3))
                .collect();
            let whole = rr == (0..rows) && cc == (0..cols);
            if far.len() >= 5 || !widen || whole {
                break (free, far);
            }
            rr = rr.start.saturating_sub(1)..(rr.end + 1).min(rows);
            cc = cc.start.saturating_sub(1)..(cc.end + 1).min(cols);
        };
        if far.len() < 5 {
            far = free
                .iter()
                .copied()
                .filter(|&p| off_route(route, p, 1))
                .collect();
        }
        far.shuffle(rng);
        test.extend(far.iter().take(3));
        train.extend(far.iter().skip(3).take(2));
    }
    (test, train)
}

/// When no block had room: the same draw over the whole grid, so a world always has test starts
/// off the route (any free cell but the start and goal, should the route cover every one).
pub(super) fn anywhere(
    cells: &[Vec<u8>],
    goal: Cell,
    route: &[Cell],
    rng: &mut ChaCha8Rng,
) -> (Vec<Cell>, Vec<Cell>) {
    let whole = [(0..cells.len(), 0..cells[0].len())];
    let (test, train) = pick(cells, goal, route, &whole, false, rng);
    if !test.is_empty() {
        return (test, train);
    }
    let any = (0..cells.len())
        .flat_map(|r| (0..cells[0].len()).map(move |c| (r, c)))
        .find(|&(r, c)| !matches!(cells[r][c], b'#' | b'S' | b'G'))
        .expect("a generated world has a free cell besides the start and goal");
    (vec![any], vec![(0, 0)])
}
