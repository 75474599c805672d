//! Experiments split over machines (`hiirl experiment --shard K/N`, `hiirl experiment merge`):
//! the deterministic slices of the run list, the shard results file, and the checks that let
//! merged shards stand for one unsharded run.

use super::driver::RunSummary;
use crate::world::map_file::{sha256_hex, MapSource};
use crate::world::{MapError, World};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

mod consistent;
mod error;
mod identity;
mod merge;
mod read;

pub use error::MergeError;
pub use identity::Identity;
pub use merge::{merge, Merged};
pub use read::{parse_shard, read_shards};

/// The `format` of a shard file, so a merge refuses any other JSON.
pub const SHARD_FORMAT: &str = "hiirl-experiment-shard";
/// The shard file's format version (2: with a [`ShardFile::checksum`]).
pub const SHARD_VERSION: u32 = 2;
/// Most shards an experiment is split into.
pub const SHARDS_MAX: usize = 100_000;
/// Most seeds an experiment runs per map and method.
pub const SEEDS_MAX: u64 = 1000;
/// Most maps, and most methods, an experiment names.
pub const LIST_MAX: usize = 1000;
/// Most runs in one experiment (a run list is sized by it before anything else is read).
pub const RUNS_MAX: usize = 1_000_000;
/// Most bytes of a shard file read (as a session's).
pub const MAX_SHARD_BYTES: u64 = crate::world::limits::MAX_SESSION_BYTES;

/// Slice `k` of `n` of an experiment's run list: the runs whose index `i` has `i % n == k`.
///
/// Round-robin rather than contiguous blocks: the list is map-major and a parking run takes
/// 10-60 times a grid run, so blocks would give the last shards all the parking runs, while
/// round-robin gives every shard each map's runs to within one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Slice {
    /// Which slice, `0..n`.
    pub k: usize,
    /// How many slices.
    pub n: usize,
}

impl Slice {
    /// Parse `K/N` (`0 <= K < N`, `1 <= N <= SHARDS_MAX`); the message names the allowed form.
    pub fn parse(s: &str) -> Result<Self, String> {
        let bad = || format!("`{s}` is not K/N with 0 <= K < N <= {SHARDS_MAX} (e.g. 0/4)");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (k, n): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if n == 0 || n > SHARDS_MAX || k >= n {
            return Err(bad());
        }
        Ok(Slice { k, n })
    }

    /// The indices of this slice's runs in a run list of `total` runs, ascending.
    pub fn indices(self, total: usize) -> Vec<usize> {
        (self.k..total).step_by(self.n.max(1)).collect()
    }

    /// The shard file's name: `shard-K-of-N.json` (so the shards of one experiment may share
    /// a folder).
    pub fn file_name(self) -> String {
        format!("shard-{}-of-{}.json", self.k, self.n)
    }
}

impl fmt::Display for Slice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

/// A map as an experiment ran on it: the path given, its name and the hash of its bytes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapRecord {
    /// The path as given on the command line.
    pub path: String,
    /// The map's name.
    pub name: String,
    /// SHA-256 of the map file's bytes, hex.
    pub sha256: String,
}

impl MapRecord {
    /// How a shard records the map `source` that built `world` (its hash is the source's: the
    /// hash of the file's bytes as read).
    pub fn of(source: &MapSource, world: &World) -> Self {
        MapRecord {
            path: source.path.display().to_string(),
            name: world.name.clone(),
            sha256: source.sha256.clone(),
        }
    }
}

/// Read and validate the map at `path` ([`MapSource::load`]: the errors every command gives),
/// with its record.
pub fn load_map(path: &Path) -> Result<(World, MapRecord), MapError> {
    let (world, source) = MapSource::load(path)?;
    let record = MapRecord::of(&source, &world);
    Ok((world, record))
}

/// One run of a shard, with its index in the whole run list.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardRun {
    /// Index in the whole run list.
    pub index: usize,
    /// What the run gave (as in results.json).
    pub run: RunSummary,
}

/// What `hiirl experiment --shard K/N` writes: its slice, the whole command's identity, and
/// the runs it holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardFile {
    /// [`SHARD_FORMAT`].
    pub format: String,
    /// [`SHARD_VERSION`].
    pub version: u32,
    /// Which slice.
    pub shard: Slice,
    /// The experiment the slice is of.
    pub identity: Identity,
    /// The command line that ran the shard.
    pub command: String,
    /// Runs in parallel.
    pub jobs: usize,
    /// Wall time of the shard, in seconds.
    pub wall_seconds: f64,
    /// The indices of the slice's runs.
    pub indices: Vec<usize>,
    /// The runs that ended, by index.
    pub runs: Vec<ShardRun>,
    /// The runs that failed, as `map method seed N: why`.
    pub failed: Vec<String>,
    /// The machine and build that ran the slice (`None` in shards written before it was kept).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub made_on: Option<crate::cpu::MadeOn>,
    /// SHA-256 of the file's JSON with this field empty ([`ShardFile::seal`]): a shard edited
    /// or damaged after it was written is refused instead of merged into other results.
    pub checksum: String,
}

impl ShardFile {
    /// The hash [`ShardFile::checksum`] holds: of the compact JSON with that field empty.
    pub fn content_hash(&self) -> String {
        let bare = ShardFile {
            checksum: String::new(),
            ..self.clone()
        };
        sha256_hex(serde_json::to_string(&bare).unwrap_or_default().as_bytes())
    }

    /// Set the checksum, as the last step before writing.
    pub fn seal(mut self) -> Self {
        self.checksum = self.content_hash();
        self
    }

    /// Every number sized by before the runs are looked at, in range, and the slice's own
    /// lists consistent: `k < n <= SHARDS_MAX`, seeds, maps, methods and runs within their
    /// limits and `runs` = maps x methods x seeds, the indices exactly the slice's.
    fn check(&self) -> Result<(), String> {
        let Slice { k, n } = self.shard;
        if n == 0 || n > SHARDS_MAX || k >= n {
            return Err(format!(
                "its slice `{k}/{n}` is not K/N with 0 <= K < N <= {SHARDS_MAX}"
            ));
        }
        let id = &self.identity;
        if !(1..=SEEDS_MAX).contains(&id.seeds) {
            return Err(format!(
                "its seeds = {} is out of range: it must be from 1 to {SEEDS_MAX}",
                id.seeds
            ));
        }
        for (what, len) in [("maps", id.maps.len()), ("methods", id.methods.len())] {
            if !(1..=LIST_MAX).contains(&len) {
                return Err(format!(
                    "it names {len} {what}: from 1 to {LIST_MAX} are allowed"
                ));
            }
        }
        let whole = (id.maps.len() * id.methods.len()).checked_mul(id.seeds as usize);
        if whole != Some(id.runs) || id.runs > RUNS_MAX {
            return Err(format!(
                "its runs = {} is not its {} maps x {} methods x {} seeds (at most {RUNS_MAX})",
                id.runs,
                id.maps.len(),
                id.methods.len(),
                id.seeds
            ));
        }
        let want = id.runs.saturating_sub(k).div_ceil(n);
        let exact = self.indices.len() == want
            && self
                .indices
                .iter()
                .enumerate()
                .all(|(j, &i)| i == k + j * n);
        if !exact {
            return Err(format!(
                "its indices are not slice {} of {} runs (runs i with i % {n} == {k})",
                self.shard, id.runs
            ));
        }
        if self.runs.len() > want || self.failed.len() > want {
            return Err(format!(
                "it holds {} runs and {} failures for a slice of {want} runs",
                self.runs.len(),
                self.failed.len()
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slices_parse_k_of_n_and_refuse_anything_else() {
        assert_eq!(Slice::parse("2/5"), Ok(Slice { k: 2, n: 5 }));
        assert_eq!(Slice::parse("0/1"), Ok(Slice { k: 0, n: 1 }));
        for bad in ["5/5", "0/0", "1", "-1/3", "a/b", "1/2/3", "", "0/100001"] {
            let err = Slice::parse(bad).unwrap_err();
            assert!(err.contains("is not K/N"), "{bad}: {err}");
        }
        assert_eq!(Slice { k: 3, n: 7 }.to_string(), "3/7");
        assert_eq!(Slice { k: 3, n: 7 }.file_name(), "shard-3-of-7.json");
    }

    #[test]
    fn a_shard_files_floats_read_back_bit_identical() {
        // serde_json's default float parsing is off by an ulp now and then (it was for
        // 100.83333333333333 in a terrain16 run): shards must read back exactly.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(13);
        let mut xs: Vec<f64> = vec![100.83333333333333, 53.666666666666664, 0.1 + 0.2];
        xs.extend((0..2000).map(|_| rng.random::<f64>() * 10f64.powi(rng.random_range(-5..6))));
        let text = serde_json::to_string(&xs).unwrap();
        let back: Vec<f64> = serde_json::from_str(&text).unwrap();
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&back), bits(&xs));
    }

    #[test]
    fn slices_cover_every_run_once_and_share_each_maps_runs_to_within_one() {
        // 4 maps x 4 methods x 5 seeds, map-major as `plan` orders them.
        let (maps, per_map) = (4, 20);
        let total = maps * per_map;
        for n in 1..=total + 3 {
            let mut seen = vec![0; total];
            let mut per_shard_map = vec![vec![0usize; maps]; n];
            for (k, counts) in per_shard_map.iter_mut().enumerate() {
                for i in (Slice { k, n }).indices(total) {
                    seen[i] += 1;
                    counts[i / per_map] += 1;
                }
            }
            assert!(seen.iter().all(|&c| c == 1), "n = {n}");
            for m in 0..maps {
                let counts: Vec<usize> = per_shard_map.iter().map(|s| s[m]).collect();
                let (lo, hi) = (counts.iter().min().unwrap(), counts.iter().max().unwrap());
                assert!(hi - lo <= 1, "n = {n}, map {m}: {counts:?}");
            }
        }
    }
}
