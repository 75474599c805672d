//! The `tworoutes` family: a short corridor crossed by a mud strip beside a longer plain detour
//! around a wall block, the two routes' costs 2 apart.

use super::{Laid, Stars, MUD, MUD_COST, OPEN_STAR_EVERY};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Lay a `tworoutes` world (the start top-left, the goal bottom-left): an open band of `top`
/// rows across the top, below it a corridor of width `w` down the left edge and a wall block
/// right of it (to the last row but one, up to column `span`), plain ground beyond. Down the
/// corridor crosses a mud strip of `h` rows (4 more a row than plain); round the block is
/// `2 span` steps longer. `span` is odd and `h` half of it rounded down or up, so one route is 2
/// cheaper than the other from the start, the seed's choice which. The test starts lie in the
/// top band, where that trade-off decides the route (from column `c` it shifts by `2 c`).
pub(super) fn lay(cols: usize, rows: usize, rng: &mut ChaCha8Rng) -> Laid {
    // Room above the strip for the test starts, and below it before the last row.
    let top = (rows / 4).max(2);
    let h_max = rows - 2 - top;
    let span_max = (cols - 3).min(2 * h_max - 1);
    let span_min = 5.min(span_max);
    let mut span = rng.random_range(span_min..=span_max);
    if span % 2 == 0 {
        span -= 1;
    }
    let w = rng.random_range(2..=3.min(span - 2));
    let direct_cheaper = rng.random_bool(0.5);
    let h = if direct_cheaper {
        (span - 1) / 2
    } else {
        span.div_ceil(2)
    };
    let y = rng.random_range(top..=rows - 2 - h);
    let mut cells = vec![vec![b'.'; cols]; rows];
    for row in cells.iter_mut().take(rows - 1).skip(top) {
        row[w..span].iter_mut().for_each(|c| *c = b'#');
    }
    for row in cells.iter_mut().skip(y).take(h) {
        row[..w].iter_mut().for_each(|c| *c = b'm');
    }
    let cheaper = if direct_cheaper {
        "the corridor"
    } else {
        "the detour"
    };
    Laid {
        cells,
        goal: (rows - 1, 0),
        terrain: vec![MUD],
        stars: Stars::EveryKth(OPEN_STAR_EVERY),
        blocks: vec![(0..top, 0..(span + 3).min(cols))],
        what: format!(
            "a corridor crossed by a mud strip (cost {MUD_COST}) beside a longer plain detour round a wall block, 2 apart in cost from the start ({cheaper} is cheaper); the test starts above the block, where the trade-off decides; stars every {OPEN_STAR_EVERY}th state of the start's route"
        ),
    }
}
