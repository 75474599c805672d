//! Experiments split over machines (`hiirl experiment --shard K/N`, `hiirl experiment merge`):
//! the deterministic slices of the run list, the shard results file, and the checks that let
//! merged shards stand for one unsharded run.

use super::driver::RunSummary;
use super::experiment::{paper_order, plan, Overrides, SettingsError};
use super::imperfect::TeacherKind;
use super::protocol::Method;
use crate::irl::net::NetKind;
use crate::world::map_file::{sha256_hex, MapSource};
use crate::world::{MapError, World};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::{Path, PathBuf};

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

/// What makes two shards parts of one experiment: everything that decides the run list and
/// each run's result (the parallelism and the output folder do not).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Identity {
    /// The version of hiirl that ran the shard.
    pub hiirl: String,
    /// The maps, in the order given.
    pub maps: Vec<MapRecord>,
    /// The methods, in the order given.
    pub methods: Vec<Method>,
    /// The reward net.
    pub net: NetKind,
    /// Seeds `1..=seeds`.
    pub seeds: u64,
    /// The automated teacher.
    pub teacher: TeacherKind,
    /// The command line's overrides of the maps' settings.
    pub overrides: Overrides,
    /// Runs in the whole (unsharded) run list.
    pub runs: usize,
}

impl Identity {
    /// The unsharded command this experiment is, writing to `out`.
    pub fn command(&self, out: &Path) -> String {
        let list = |v: Vec<String>| v.join(",");
        let mut c = format!(
            "hiirl experiment --maps {} --methods {} --net {} --seeds {}",
            list(self.maps.iter().map(|m| m.path.clone()).collect()),
            list(self.methods.iter().map(|m| m.name().to_string()).collect()),
            self.net.name(),
            self.seeds
        );
        if !self.teacher.is_expert() {
            c.push_str(&format!(" --teacher {}", self.teacher));
        }
        for flag in self.overrides.flags() {
            c.push(' ');
            c.push_str(&flag);
        }
        c.push_str(&format!(" --out {}", out.display()));
        c
    }

    /// The first thing in which `self` and `other` differ, said as each has it; `None` if
    /// they are the same experiment.
    pub fn difference(&self, other: &Identity) -> Option<(String, String)> {
        let maps = |i: &Identity| {
            let paths: Vec<&str> = i.maps.iter().map(|m| m.path.as_str()).collect();
            format!("--maps {}", paths.join(","))
        };
        let methods = |i: &Identity| {
            let names: Vec<&str> = i.methods.iter().map(|m| m.name()).collect();
            format!("--methods {}", names.join(","))
        };
        let pair = |a: String, b: String| (a != b).then_some((a, b));
        pair(
            format!("hiirl {}", self.hiirl),
            format!("hiirl {}", other.hiirl),
        )
        .or_else(|| pair(maps(self), maps(other)))
        .or_else(|| pair(methods(self), methods(other)))
        .or_else(|| {
            pair(
                format!("--net {}", self.net.name()),
                format!("--net {}", other.net.name()),
            )
        })
        .or_else(|| {
            pair(
                format!("--seeds {}", self.seeds),
                format!("--seeds {}", other.seeds),
            )
        })
        .or_else(|| {
            pair(
                format!("--teacher {}", self.teacher),
                format!("--teacher {}", other.teacher),
            )
        })
        .or_else(|| {
            let flags = |o: &Overrides| {
                let f = o.flags();
                if f.is_empty() {
                    "no overrides".to_string()
                } else {
                    f.join(" ")
                }
            };
            pair(flags(&self.overrides), flags(&other.overrides))
        })
        .or_else(|| {
            pair(
                format!("{} runs", self.runs),
                format!("{} runs", other.runs),
            )
        })
    }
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

/// `items` joined by `, `, at most the first 10, then how many more.
fn short_list(items: impl Iterator<Item = String>) -> String {
    let all: Vec<String> = items.collect();
    let mut text = all.iter().take(10).cloned().collect::<Vec<_>>().join(", ");
    if all.len() > 10 {
        text.push_str(&format!(" and {} more", all.len() - 10));
    }
    text
}

/// Parse a shard file's bytes (`label` names it in errors) and check it on its own: its
/// format, its checksum, and every number that anything is sized by.
pub fn parse_shard(bytes: &[u8], label: &str) -> Result<ShardFile, MergeError> {
    let not = |why: String| MergeError::NotShard {
        path: label.to_string(),
        why,
    };
    let v: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| not(e.to_string()))?;
    let (format, version) = (v.get("format"), v.get("version"));
    match (format.and_then(|f| f.as_str()), version.and_then(|v| v.as_u64())) {
        (Some(SHARD_FORMAT), Some(v)) if v == u64::from(SHARD_VERSION) => {}
        (Some(SHARD_FORMAT), Some(v)) => {
            return Err(not(format!(
                "it is shard format version {v}; this build reads version {SHARD_VERSION} (run the shard again with this build)"
            )))
        }
        (Some(f), _) => {
            return Err(not(format!(
                "its format is `{}`, not `{SHARD_FORMAT}` version {SHARD_VERSION}",
                f.escape_debug()
            )))
        }
        (None, _) => {
            return Err(not(format!(
                "it has no `format: {SHARD_FORMAT}` field (an experiment's results.json? merge takes the shard-K-of-N.json files)"
            )))
        }
    }
    let shard: ShardFile = serde_json::from_value(v).map_err(|e| not(e.to_string()))?;
    if shard.content_hash() != shard.checksum {
        return Err(not(
            "its checksum does not match its content (the file was edited or damaged after it was written); run the shard again".to_string(),
        ));
    }
    shard.check().map_err(not)?;
    Ok(shard)
}

/// Why shards cannot be merged (nothing is written then).
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// No shard folder was given.
    #[error("no shard folders given")]
    NoInput,
    /// A shard folder or file cannot be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The path.
        path: String,
        /// Why.
        source: std::io::Error,
    },
    /// A folder holds no shard file.
    #[error("{0} holds no shard file (shard-K-of-N.json)")]
    NoShard(String),
    /// A file is not a shard file of this version.
    #[error("{path} is not a hiirl experiment shard file: {why}")]
    NotShard {
        /// The file.
        path: String,
        /// Why.
        why: String,
    },
    /// Shards split the experiment into different numbers of slices.
    #[error("the shards split the experiment differently (N mismatch): {a} is shard {sa}, {b} is shard {sb}")]
    NMismatch {
        /// One file.
        a: String,
        /// Its slice.
        sa: Slice,
        /// Another file.
        b: String,
        /// Its slice.
        sb: Slice,
    },
    /// Shards of different experiments.
    #[error("shards of different commands: {a} ran {what_a}, but {b} ran {what_b}")]
    DifferentCommands {
        /// One file.
        a: String,
        /// What it ran.
        what_a: String,
        /// Another file.
        b: String,
        /// What that one ran.
        what_b: String,
    },
    /// A map's bytes differ between two shards.
    #[error("map `{name}` ({path}) differs between shards: {a}, but {b}")]
    MapDiffers {
        /// The map's name.
        name: String,
        /// Its path.
        path: String,
        /// One file and the map's hash there.
        a: String,
        /// Another file and the map's hash there.
        b: String,
    },
    /// The same slice twice.
    #[error("shard {slice} is given twice: {a} and {b}")]
    Twice {
        /// The slice.
        slice: Slice,
        /// One file.
        a: String,
        /// The other.
        b: String,
    },
    /// Slices missing.
    #[error("shards missing: {missing} (a merge needs all {n} slices; given: {given})")]
    Missing {
        /// The missing slices, e.g. `2, 5`.
        missing: String,
        /// N.
        n: usize,
        /// The given ones.
        given: String,
    },
    /// A shard lacks runs of its slice (they failed, or the file was edited).
    #[error("shard {slice} ({path}) is incomplete: runs {missing} of its slice are missing{why}")]
    Incomplete {
        /// The slice.
        slice: Slice,
        /// The file.
        path: String,
        /// The missing run indices.
        missing: String,
        /// The failures the shard recorded, if any.
        why: String,
    },
    /// A shard's runs are not its slice's, or not the command's.
    #[error("shard {slice} ({path}) does not hold its slice's runs: {why}")]
    WrongRuns {
        /// The slice.
        slice: Slice,
        /// The file.
        path: String,
        /// What is wrong.
        why: String,
    },
    /// A map cannot be read now.
    #[error("cannot check map `{name}` the shards ran on (run merge where the shards ran, or give the same paths): {source}")]
    MapUnreadable {
        /// The map's name.
        name: String,
        /// Why.
        source: MapError,
    },
    /// A map changed since the shards ran.
    #[error("map `{name}` ({path}) has changed since the shards ran (sha256 now {now}, the shards ran on {then}); restore it or run the shards again")]
    MapChanged {
        /// The map's name.
        name: String,
        /// Its path.
        path: String,
        /// Its hash now.
        now: String,
        /// Its hash when the shards ran.
        then: String,
    },
    /// The recorded settings are out of range (an edited file).
    #[error(transparent)]
    Settings(#[from] SettingsError),
}

/// Shards that together are one whole experiment.
#[derive(Debug)]
pub struct Merged {
    /// The experiment.
    pub identity: Identity,
    /// Its maps, loaded now (and checked against their hashes).
    pub worlds: Vec<World>,
    /// Every run with its world's index, in the order of an unsharded run's results.
    pub runs: Vec<(usize, RunSummary)>,
    /// The shards with their files, by slice.
    pub shards: Vec<(PathBuf, ShardFile)>,
}

/// The shard files in `paths`: each a shard file, or a folder whose `shard-*-of-*.json` files
/// are all taken (in name order).
pub fn read_shards(paths: &[PathBuf]) -> Result<Vec<(PathBuf, ShardFile)>, MergeError> {
    let io = |p: &Path, source| MergeError::Io {
        path: p.display().to_string(),
        source,
    };
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut mine: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| io(p, e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    f.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
                        n.starts_with("shard-") && n.contains("-of-") && n.ends_with(".json")
                    })
                })
                .collect();
            if mine.is_empty() {
                return Err(MergeError::NoShard(p.display().to_string()));
            }
            mine.sort();
            files.extend(mine);
        } else {
            files.push(p.clone());
        }
    }
    files
        .into_iter()
        .map(|f| {
            let bytes = read_shard_bytes(&f)?;
            let shard = parse_shard(&bytes, &f.display().to_string())?;
            Ok((f, shard))
        })
        .collect()
}

/// A shard file's bytes, read as a map is: a regular file or a pipe, at most
/// [`MAX_SHARD_BYTES`], a FIFO without a writer and a device refused at once.
fn read_shard_bytes(f: &Path) -> Result<Vec<u8>, MergeError> {
    use crate::world::map_file::read::{read_bounded, Refused};
    let not = |why: String| MergeError::NotShard {
        path: f.display().to_string(),
        why,
    };
    read_bounded(f, MAX_SHARD_BYTES).map_err(|e| match e {
        Refused::Io(source) => MergeError::Io {
            path: f.display().to_string(),
            source,
        },
        Refused::NotAFile(what) => not(format!("it is {what}, not a file")),
        Refused::TooBig => not(format!(
            "it is larger than the limit of {MAX_SHARD_BYTES} bytes (64 MiB)"
        )),
        Refused::EmptyPipe => {
            not("it is a pipe that gave no data (a named pipe that nothing writes to?)".into())
        }
    })
}

/// Check that `shards` are every slice, once, of one experiment whose maps are unchanged, and
/// put their runs in the order an unsharded run gives them.
pub fn merge(mut shards: Vec<(PathBuf, ShardFile)>) -> Result<Merged, MergeError> {
    let name = |p: &Path| p.display().to_string();
    for (p, s) in &shards {
        s.check()
            .map_err(|why| MergeError::NotShard { path: name(p), why })?;
    }
    let ((p0, first), rest) = shards.split_first().ok_or(MergeError::NoInput)?;
    for (p, s) in rest {
        if s.shard.n != first.shard.n {
            return Err(MergeError::NMismatch {
                a: name(p0),
                sa: first.shard,
                b: name(p),
                sb: s.shard,
            });
        }
    }
    for (p, s) in rest {
        let (a, b) = (&first.identity, &s.identity);
        let same_paths = a.maps.len() == b.maps.len()
            && a.maps.iter().zip(&b.maps).all(|(x, y)| x.path == y.path);
        if same_paths {
            if let Some((x, y)) = a.maps.iter().zip(&b.maps).find(|(x, y)| x != y) {
                return Err(MergeError::MapDiffers {
                    name: x.name.clone(),
                    path: x.path.clone(),
                    a: format!("{} ran it with sha256 {}", name(p0), x.sha256),
                    b: format!("{} with sha256 {}", name(p), y.sha256),
                });
            }
        }
        if let Some((what_a, what_b)) = a.difference(b) {
            return Err(MergeError::DifferentCommands {
                a: name(p0),
                what_a,
                b: name(p),
                what_b,
            });
        }
    }
    let n = first.shard.n;
    let identity = first.identity.clone();
    shards.sort_by_key(|(_, s)| s.shard.k);
    for pair in shards.windows(2) {
        if pair[0].1.shard == pair[1].1.shard {
            return Err(MergeError::Twice {
                slice: pair[0].1.shard,
                a: name(&pair[0].0),
                b: name(&pair[1].0),
            });
        }
    }
    if shards.len() != n {
        // Sorted by k, each once, every k < n: what is missing is a walk along them.
        let given: std::collections::HashSet<usize> =
            shards.iter().map(|(_, s)| s.shard.k).collect();
        return Err(MergeError::Missing {
            missing: short_list(
                (0..n)
                    .filter(|k| !given.contains(k))
                    .map(|k| format!("{k}/{n}")),
            ),
            n,
            given: short_list(shards.iter().map(|(_, s)| s.shard.to_string())),
        });
    }
    // The maps as they are now, against the hashes the shards ran on.
    let mut worlds = Vec::new();
    for rec in &identity.maps {
        let (world, now) =
            load_map(Path::new(&rec.path)).map_err(|source| MergeError::MapUnreadable {
                name: rec.name.clone(),
                source,
            })?;
        if now.sha256 != rec.sha256 {
            return Err(MergeError::MapChanged {
                name: rec.name.clone(),
                path: rec.path.clone(),
                now: now.sha256,
                then: rec.sha256.clone(),
            });
        }
        worlds.push(world);
    }
    let jobs = plan(
        &worlds,
        &identity.methods,
        identity.net,
        identity.seeds,
        identity.overrides,
    )?;
    let mut runs = Vec::with_capacity(jobs.len());
    for (path, s) in &shards {
        let wrong = |why: String| MergeError::WrongRuns {
            slice: s.shard,
            path: name(path),
            why,
        };
        // `check` made the indices exactly the slice of `identity.runs`.
        if jobs.len() != identity.runs {
            return Err(wrong(format!(
                "it is a slice of {} runs, but the command has {} runs",
                identity.runs,
                jobs.len()
            )));
        }
        let mine = |i: usize| i < identity.runs && i % n == s.shard.k;
        let mut held: Vec<usize> = s.runs.iter().map(|r| r.index).collect();
        held.sort_unstable();
        held.dedup();
        if held.len() != s.runs.len() || !held.iter().all(|&i| mine(i)) {
            return Err(wrong(format!(
                "it holds runs {}, which are not each once of its slice (runs i < {} with i % {n} == {})",
                short_list(s.runs.iter().map(|r| r.index.to_string())),
                identity.runs,
                s.shard.k
            )));
        }
        if held.len() != s.indices.len() {
            let held: std::collections::HashSet<usize> = held.into_iter().collect();
            let missing = short_list(
                s.indices
                    .iter()
                    .filter(|i| !held.contains(i))
                    .map(|i| i.to_string()),
            );
            return Err(MergeError::Incomplete {
                slice: s.shard,
                path: name(path),
                missing,
                why: if s.failed.is_empty() {
                    String::new()
                } else {
                    format!(" (failed: {})", short_list(s.failed.iter().cloned()))
                },
            });
        }
        for r in &s.runs {
            let job = &jobs[r.index];
            let expect = (
                worlds[job.world].name.as_str(),
                job.method,
                job.seed,
                identity.net,
                identity.teacher,
            );
            let got = (
                r.run.map.as_str(),
                r.run.method,
                r.run.seed,
                r.run.net,
                r.run.teacher,
            );
            if got != expect {
                return Err(wrong(format!(
                    "its run {} is {} {} seed {}, but the command's run {} is {} {} seed {}",
                    r.index,
                    got.0,
                    got.1.name(),
                    got.2,
                    r.index,
                    expect.0,
                    expect.1.name(),
                    expect.2
                )));
            }
            runs.push((job.world, r.run.clone()));
        }
    }
    paper_order(&mut runs);
    Ok(Merged {
        identity,
        worlds,
        runs,
        shards,
    })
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
