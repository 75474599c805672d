//! The `open` and `gated` families: mud blobs on a plain field, or above a wall belt with one gap.

use super::{starts, Family, Laid, Stars, MUD, MUD_COST, OPEN_STAR_EVERY};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Lay an `open` or `gated` world: on `gated` a wall belt two thirds down with one gap (the
/// star), then mud blobs (above the belt on `gated`). The random draws are in the order they
/// always were, so a seed gives the file it always gave.
pub(super) fn lay(family: Family, cols: usize, rows: usize, rng: &mut ChaCha8Rng) -> Laid {
    let mut cells = vec![vec![b'.'; cols]; rows];
    let (belt, gap) = match family {
        Family::Gated => {
            let belt = rows * 2 / 3;
            let gap = rng.random_range(1..cols - 1);
            for (c, cell) in cells[belt].iter_mut().enumerate() {
                if c != gap {
                    *cell = b'#';
                }
            }
            (Some(belt), Some((belt, gap)))
        }
        _ => (None, None),
    };
    // Mud blobs: discs of radius 1 or 2 around random centres (above the belt on `gated`).
    let mud_rows = belt.unwrap_or(rows);
    blobs(&mut cells, mud_rows, rows * cols / 20, rng);
    // The goal: bottom-right on `open`; on `gated` the bottom corner away from the gap, so the
    // route turns at it.
    let goal = match gap {
        Some((_, g)) if g < cols / 2 => (rows - 1, cols - 1),
        Some(_) => (rows - 1, 0),
        None => (rows - 1, cols - 1),
    };
    let (stars, what) = match gap {
        Some(g) => (
            Stars::Fixed(vec![g]),
            format!("mud zones (cost {MUD_COST}) above a wall belt with one gap, every route's bottleneck; the star is the gap"),
        ),
        None => (
            Stars::EveryKth(OPEN_STAR_EVERY),
            format!("mud blobs (cost {MUD_COST}) on an open field without walls; stars every {OPEN_STAR_EVERY}th state of the start's route"),
        ),
    };
    Laid {
        cells,
        goal,
        terrain: vec![MUD],
        stars,
        blocks: starts::corners(rows, cols, family == Family::Open),
        what,
    }
}

/// `count` mud discs of radius 1 or 2 around random centres in the first `mud_rows` rows, on
/// plain cells only.
fn blobs(cells: &mut [Vec<u8>], mud_rows: usize, count: usize, rng: &mut ChaCha8Rng) {
    let cols = cells[0].len();
    for _ in 0..count {
        let (r0, c0) = (rng.random_range(0..mud_rows), rng.random_range(0..cols));
        let radius: i64 = rng.random_range(1..=2);
        for (r, row) in cells.iter_mut().enumerate().take(mud_rows) {
            for (c, cell) in row.iter_mut().enumerate() {
                let (dr, dc) = (r as i64 - r0 as i64, c as i64 - c0 as i64);
                if dr * dr + dc * dc <= radius * radius && *cell == b'.' {
                    *cell = b'm';
                }
            }
        }
    }
}
