//! The `rooms`, `maze` and `classes` families: rooms joined by doors, a maze with loops, and an
//! open field of several terrain classes.

use super::{starts, Cell, Class, Laid, Stars, MUD, MUD_COST, OPEN_STAR_EVERY};
use super::{SAND_COST, SWAMP_COST};
use rand::seq::{IndexedRandom, SliceRandom};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// Doors beyond a spanning tree of the rooms, so some rooms have two ways between them.
const EXTRA_DOORS: usize = 2;

/// Discs of radius 1 or 2 of the classes `pick` draws around `count` random centres, painted on
/// plain cells that `keep` does not protect.
fn blobs(
    cells: &mut [Vec<u8>],
    count: usize,
    max_radius: i64,
    rng: &mut ChaCha8Rng,
    pick: &mut dyn FnMut(&mut ChaCha8Rng) -> u8,
    keep: &dyn Fn(Cell) -> bool,
) {
    let (rows, cols) = (cells.len(), cells[0].len());
    for _ in 0..count {
        let (r0, c0) = (rng.random_range(0..rows), rng.random_range(0..cols));
        let radius: i64 = rng.random_range(1..=max_radius);
        let class = pick(rng);
        for (r, row) in cells.iter_mut().enumerate() {
            for (c, cell) in row.iter_mut().enumerate() {
                let (dr, dc) = (r as i64 - r0 as i64, c as i64 - c0 as i64);
                if dr * dr + dc * dc <= radius * radius && *cell == b'.' && !keep((r, c)) {
                    *cell = class;
                }
            }
        }
    }
}

/// The three spans of rows (or columns) between the two walls at `walls` in `n`.
fn spans(walls: [usize; 2], n: usize) -> [std::ops::Range<usize>; 3] {
    [0..walls[0], walls[0] + 1..walls[1], walls[1] + 1..n]
}

/// The room of `parent` (union-find over the 9 rooms) that `i` belongs to.
fn root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// `rooms`: 3x3 rooms split by wall lines a third and two thirds across, joined by doors (a
/// random spanning tree of the rooms and [`EXTRA_DOORS`] more), with mud blobs inside the
/// rooms; the goal is the bottom-right corner and the stars are the doors the route takes.
pub(super) fn rooms(cols: usize, rows: usize, rng: &mut ChaCha8Rng) -> Laid {
    let mut cells = vec![vec![b'.'; cols]; rows];
    let (wr, wc) = ([rows / 3, 2 * rows / 3], [cols / 3, 2 * cols / 3]);
    for r in wr {
        cells[r].iter_mut().for_each(|c| *c = b'#');
    }
    for row in cells.iter_mut() {
        for c in wc {
            row[c] = b'#';
        }
    }
    let (rs, cs) = (spans(wr, rows), spans(wc, cols));
    // Walls between neighbouring rooms (i, j): to the right, and below.
    let mut edges: Vec<(usize, usize, bool)> = (0..3)
        .flat_map(|i| (0..3).flat_map(move |j| [(i, j, true), (i, j, false)]))
        .filter(|&(i, j, right)| if right { j < 2 } else { i < 2 })
        .collect();
    edges.shuffle(rng);
    let mut parent: Vec<usize> = (0..9).collect();
    let (mut tree, mut spare) = (Vec::new(), Vec::new());
    for e in edges {
        let (i, j, right) = e;
        let other = if right {
            i * 3 + j + 1
        } else {
            (i + 1) * 3 + j
        };
        let (a, b) = (root(&mut parent, i * 3 + j), root(&mut parent, other));
        if a == b {
            spare.push(e);
        } else {
            parent[a] = b;
            tree.push(e);
        }
    }
    tree.extend(spare.into_iter().take(EXTRA_DOORS));
    let doors: Vec<Cell> = tree
        .into_iter()
        .map(|(i, j, right)| match right {
            true => (rng.random_range(rs[i].clone()), wc[j]),
            false => (wr[i], rng.random_range(cs[j].clone())),
        })
        .collect();
    for &(r, c) in &doors {
        cells[r][c] = b'.';
    }
    let keep = |p: Cell| doors.contains(&p);
    blobs(&mut cells, rows * cols / 24, 2, rng, &mut |_| b'm', &keep);
    Laid {
        cells,
        goal: (rows - 1, cols - 1),
        terrain: vec![MUD],
        stars: Stars::OnRoute(doors),
        blocks: starts::corners(rows, cols, true),
        what: format!(
            "3x3 rooms joined by doors ({EXTRA_DOORS} more than a tree needs, so some rooms have two ways between them), mud (cost {MUD_COST}) inside; the stars are the doors the start's route takes"
        ),
    }
}

/// The four moves of a maze cell, as `(row, column)` offsets.
const STEPS: [(i64, i64); 4] = [(-1, 0), (1, 0), (0, -1), (0, 1)];

/// `maze`: a random depth-first maze on the even cells (walls between them), a fifth as many
/// extra openings as it has cells (loops, so there are several routes), and mud discs on its
/// corridors; the goal is the bottom-right maze cell and the stars every 6th state of the route.
pub(super) fn maze(cols: usize, rows: usize, rng: &mut ChaCha8Rng) -> Laid {
    let mut cells = vec![vec![b'#'; cols]; rows];
    let (mr, mc) = (rows.div_ceil(2) as i64, cols.div_ceil(2) as i64);
    let mut seen = vec![false; (mr * mc) as usize];
    let mut stack = vec![(0i64, 0i64)];
    seen[0] = true;
    cells[0][0] = b'.';
    while let Some(&(i, j)) = stack.last() {
        let next: Vec<(i64, i64)> = STEPS
            .iter()
            .map(|&(di, dj)| (i + di, j + dj))
            .filter(|&(a, b)| (0..mr).contains(&a) && (0..mc).contains(&b))
            .filter(|&(a, b)| !seen[(a * mc + b) as usize])
            .collect();
        let Some(&(a, b)) = next.choose(rng) else {
            stack.pop();
            continue;
        };
        seen[(a * mc + b) as usize] = true;
        cells[(i + a) as usize][(j + b) as usize] = b'.';
        cells[2 * a as usize][2 * b as usize] = b'.';
        stack.push((a, b));
    }
    let (last_r, last_c) = (2 * (mr as usize - 1), 2 * (mc as usize - 1));
    let mut walls: Vec<Cell> = (0..=last_r)
        .flat_map(|r| (0..=last_c).map(move |c| (r, c)))
        .filter(|&(r, c)| (r + c) % 2 == 1 && cells[r][c] == b'#')
        .collect();
    walls.shuffle(rng);
    for &(r, c) in walls.iter().take((mr * mc) as usize / 5) {
        cells[r][c] = b'.';
    }
    blobs(
        &mut cells,
        (mr * mc) as usize / 3,
        1,
        rng,
        &mut |_| b'm',
        &|_| false,
    );
    Laid {
        cells,
        goal: (last_r, last_c),
        terrain: vec![MUD],
        stars: Stars::EveryKth(OPEN_STAR_EVERY),
        blocks: starts::corners(rows, cols, true),
        what: format!(
            "a maze with loops (several routes) and mud (cost {MUD_COST}) in its corridors; stars every {OPEN_STAR_EVERY}th state of the start's route"
        ),
    }
}

/// The classes of `classes`: sand, mud and swamp.
const CLASSES: [Class; 3] = [('s', "sand", SAND_COST), MUD, ('w', "swamp", SWAMP_COST)];

/// `classes`: discs of sand (half of them), mud (three in ten) and swamp (one in five) on an
/// open field without walls; the goal is the bottom-right corner, stars every 6th state.
pub(super) fn classes(cols: usize, rows: usize, rng: &mut ChaCha8Rng) -> Laid {
    let mut cells = vec![vec![b'.'; cols]; rows];
    let mut pick = |rng: &mut ChaCha8Rng| match rng.random_range(0..10) {
        0..5 => b's',
        5..8 => b'm',
        _ => b'w',
    };
    blobs(&mut cells, rows * cols / 16, 2, rng, &mut pick, &|_| false);
    Laid {
        cells,
        goal: (rows - 1, cols - 1),
        terrain: CLASSES.to_vec(),
        stars: Stars::EveryKth(OPEN_STAR_EVERY),
        blocks: starts::corners(rows, cols, true),
        what: format!(
            "sand (cost {SAND_COST}), mud (cost {MUD_COST}) and swamp (cost {SWAMP_COST}) blobs on an open field without walls; stars every {OPEN_STAR_EVERY}th state of the start's route"
        ),
    }
}
