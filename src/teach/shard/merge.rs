//! The merge of shards ([`merge`]): every slice, once, of one experiment whose maps are
//! unchanged, each holding exactly its slice's runs, put in the order an unsharded run gives.

use super::consistent::{check_run, Oracle};
use super::{load_map, Identity, MergeError, ShardFile};
use crate::teach::driver::RunSummary;
use crate::teach::experiment::{paper_order, plan, Job, Overrides};
use crate::world::World;
use std::collections::HashSet;
use std::path::{Path, PathBuf};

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

/// A file as the messages name it.
fn name(p: &Path) -> String {
    p.display().to_string()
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

/// Check that `shards` are every slice, once, of one experiment whose maps are unchanged, and
/// put their runs in the order an unsharded run gives them.
pub fn merge(mut shards: Vec<(PathBuf, ShardFile)>) -> Result<Merged, MergeError> {
    for (p, s) in &shards {
        s.check()
            .map_err(|why| MergeError::NotShard { path: name(p), why })?;
    }
    let (n, identity, worded) = one_experiment(&shards)?;
    shards.sort_by_key(|(_, s)| s.shard.k);
    every_slice_once(&shards, n)?;
    let worlds = maps_unchanged(&identity)?;
    let planned = |over: Overrides| {
        plan(
            &worlds,
            &identity.methods,
            identity.net,
            identity.seeds,
            over,
        )
    };
    let jobs = planned(identity.overrides)?;
    for (path, over) in worded {
        // Flags worded differently (`--protocol robust`, the default, against none) are one
        // command when they give every run the same settings.
        if planned(over)? != jobs {
            return Err(MergeError::DifferentCommands {
                a: name(&shards[0].0),
                what_a: flags(&identity.overrides),
                b: path,
                what_b: flags(&over),
            });
        }
    }
    let oracles: Vec<Oracle> = worlds.iter().map(Oracle::of).collect();
    let mut runs = Vec::with_capacity(jobs.len());
    for (path, s) in &shards {
        let of = Of {
            identity: &identity,
            worlds: &worlds,
            jobs: &jobs,
            oracles: &oracles,
        };
        take_slice_runs(path, s, &of, &mut runs)?;
    }
    paper_order(&mut runs);
    Ok(Merged {
        identity,
        worlds,
        runs,
        shards,
    })
}

/// The flags of `o` as a message shows them.
fn flags(o: &Overrides) -> String {
    let f = o.flags();
    if f.is_empty() {
        "no overrides".to_string()
    } else {
        f.join(" ")
    }
}

/// The number of slices and the experiment every shard is of: the first shard's, once every
/// other splits it into as many slices (checked for all first), ran the same maps' bytes, the
/// same command and the same build; with the shards whose overrides are worded differently
/// (to be compared by the settings they give, once the maps are loaded).
#[allow(clippy::type_complexity)]
fn one_experiment(
    shards: &[(PathBuf, ShardFile)],
) -> Result<(usize, Identity, Vec<(String, Overrides)>), MergeError> {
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
    let mut worded = Vec::new();
    for (p, s) in rest {
        let (a, b) = (&first.identity, &s.identity);
        same_maps(a, b, &name(p0), &name(p))?;
        let reworded = Identity {
            overrides: a.overrides,
            ..b.clone()
        };
        if let Some((what_a, what_b)) = a.difference(&reworded) {
            return Err(MergeError::DifferentCommands {
                a: name(p0),
                what_a,
                b: name(p),
                what_b,
            });
        }
        if a.overrides != b.overrides {
            worded.push((name(p), b.overrides));
        }
        if let (Some(x), Some(y)) = (&first.made_on, &s.made_on) {
            if x.hiirl != y.hiirl {
                return Err(MergeError::DifferentCommands {
                    a: name(p0),
                    what_a: format!("build hiirl {}", x.hiirl),
                    b: name(p),
                    what_b: format!("build hiirl {}", y.hiirl),
                });
            }
        }
    }
    Ok((first.shard.n, first.identity.clone(), worded))
}

/// Maps at the same paths in `a` (of file `pa`) and `b` (of `pb`) are the same maps: the same
/// bytes and the same name.
fn same_maps(a: &Identity, b: &Identity, pa: &str, pb: &str) -> Result<(), MergeError> {
    let same_paths =
        a.maps.len() == b.maps.len() && a.maps.iter().zip(&b.maps).all(|(x, y)| x.path == y.path);
    if !same_paths {
        return Ok(());
    }
    let Some((x, y)) = a.maps.iter().zip(&b.maps).find(|(x, y)| x != y) else {
        return Ok(());
    };
    let (ra, rb) = if x.sha256 == y.sha256 {
        (
            format!("{pa} names it `{}`", x.name),
            format!("{pb} names it `{}` (the same sha256 {})", y.name, y.sha256),
        )
    } else {
        (
            format!("{pa} ran it with sha256 {}", x.sha256),
            format!("{pb} with sha256 {}", y.sha256),
        )
    };
    Err(MergeError::MapDiffers {
        name: x.name.clone(),
        path: x.path.clone(),
        a: ra,
        b: rb,
    })
}

/// Shards sorted by slice hold each of the `n` slices exactly once.
fn every_slice_once(shards: &[(PathBuf, ShardFile)], n: usize) -> Result<(), MergeError> {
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
        let given: HashSet<usize> = shards.iter().map(|(_, s)| s.shard.k).collect();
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
    Ok(())
}

/// The maps as they are now, each checked against the hash the shards ran on.
fn maps_unchanged(identity: &Identity) -> Result<Vec<World>, MergeError> {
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
    Ok(worlds)
}

/// What a shard's runs are checked against: the experiment, its worlds, the command's run list
/// and each world's oracle.
struct Of<'a> {
    identity: &'a Identity,
    worlds: &'a [World],
    jobs: &'a [Job],
    oracles: &'a [Oracle],
}

/// Check that shard `s` (at `path`) holds each run of its slice once and that each is the
/// command's run at its index (`of.jobs`, planned on `of.worlds`), settings and figures
/// included, and add them to `runs`.
fn take_slice_runs(
    path: &Path,
    s: &ShardFile,
    of: &Of,
    runs: &mut Vec<(usize, RunSummary)>,
) -> Result<(), MergeError> {
    let (identity, jobs) = (of.identity, of.jobs);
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
    holds_its_slice(path, s, identity)?;
    for r in &s.runs {
        let job = &jobs[r.index];
        let expect = (
            of.worlds[job.world].name.as_str(),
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
        check_run(&r.run, job, of.oracles[job.world])
            .map_err(|why| wrong(format!("its run {}: {why}", r.index)))?;
        runs.push((job.world, r.run.clone()));
    }
    Ok(())
}

/// Shard `s` (at `path`) holds each run of its slice once, and every one of them.
fn holds_its_slice(path: &Path, s: &ShardFile, identity: &Identity) -> Result<(), MergeError> {
    let n = s.shard.n;
    let wrong = |why: String| MergeError::WrongRuns {
        slice: s.shard,
        path: name(path),
        why,
    };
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
        let held: HashSet<usize> = held.into_iter().collect();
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
    Ok(())
}
