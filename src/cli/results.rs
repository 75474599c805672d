//! What an experiment and a merge of its shards both write: results.json, one figure per map
//! and summary.md, and the checks of the output folder before any run (`hiirl experiment`,
//! `hiirl experiment merge`).

use anyhow::{Context, Result};
use hiirl::cpu::MadeOn;
use hiirl::irl::net::NetKind;
use hiirl::report::{bands, figure_stems, summary_markdown, write_figures};
use hiirl::teach::driver::RunSummary;
use hiirl::teach::imperfect::TeacherKind;
use hiirl::world::World;
use std::path::Path;

/// What results.json, the figures' titles and summary.md say besides the runs.
pub(super) struct Report<'a> {
    /// The maps, in the order given.
    pub worlds: &'a [World],
    /// The reward net.
    pub net: NetKind,
    /// The automated teacher.
    pub teacher: TeacherKind,
    /// Seeds per map and method.
    pub seeds: u64,
    /// The command, as summary.md shows it.
    pub command: &'a str,
    /// results.json.
    pub doc: serde_json::Value,
    /// summary.md's last line: the wall time.
    pub wall_line: String,
    /// The machines and builds that ran the runs (one for an experiment, a merge's shards').
    pub made_on: Vec<MadeOn>,
}

/// Write results.json, one figure per map and summary.md for `runs` (each with its world's
/// index, in results order) into `out`: the one writer of an experiment's and a merge's results.
pub(super) fn write_results(
    out: &Path,
    report: &Report,
    runs_by_world: &[(usize, RunSummary)],
) -> Result<()> {
    let worlds = report.worlds;
    let stems = figure_stems(&worlds.iter().map(|w| w.name.as_str()).collect::<Vec<_>>());
    let mut doc = report.doc.clone();
    if let Some(obj) = doc.as_object_mut() {
        obj.insert("made_on".into(), serde_json::to_value(&report.made_on)?);
    }
    write(
        &out.join("results.json"),
        serde_json::to_string_pretty(&doc)?,
    )?;
    for (w, world) in worlds.iter().enumerate() {
        let mine: Vec<&RunSummary> = runs_by_world
            .iter()
            .filter(|(i, _)| *i == w)
            .map(|(_, r)| r)
            .collect();
        let Some(first) = mine.first() else { continue };
        let teacher = if report.teacher.is_expert() {
            String::new()
        } else {
            format!(", teacher {}", report.teacher)
        };
        let title = format!(
            "{} ({} net{teacher}, {} seeds)",
            world.name,
            report.net.name(),
            report.seeds
        );
        write_figures(
            &out.join(&stems[w]),
            &title,
            &bands(&mine),
            first.judged_oracle(),
            if first.judged_on_cost() {
                "cost to complete the test tasks"
            } else {
                "steps to complete the test tasks"
            },
        )?;
    }
    let runs: Vec<RunSummary> = runs_by_world.iter().map(|(_, r)| r.clone()).collect();
    let mut md = summary_markdown(&runs, report.command);
    md.push_str(&report.wall_line);
    md.push_str(&made_on_line(&report.made_on));
    write(&out.join("summary.md"), md)
}

/// summary.md's line saying which CPU and build made the figures (map-fcn and state-cnn runs
/// repeat bit for bit only on the same kind of CPU: docs/results/README.md).
pub(super) fn made_on_line(made_on: &[MadeOn]) -> String {
    let each: Vec<String> = made_on.iter().map(MadeOn::to_string).collect();
    format!("Made on: {}.\n", each.join("; "))
}

/// The command line as results.json, summary.md and a shard record it, to be run again from
/// where it ran: the program, each `--maps` path and the `--out` folder relative to the current
/// folder when they lie under it ([`as_run`]), every other word as given. Lossy: an argument
/// that is not UTF-8 (a path) must not lose the finished runs.
pub(super) fn recorded_command() -> String {
    let here = std::env::current_dir().ok();
    recorded(std::env::args_os(), here.as_deref())
}

/// [`recorded_command`] of the words `args` run in `here`.
fn recorded(args: impl IntoIterator<Item = std::ffi::OsString>, here: Option<&Path>) -> String {
    let path = |p: &str| as_run(Path::new(p), here);
    let list = |v: &str| v.split(',').map(path).collect::<Vec<_>>().join(",");
    // What the word after a flag is: `Some(true)` a list of maps, `Some(false)` the folder.
    let mut value_of: Option<bool> = None;
    let mut words = Vec::new();
    for (i, arg) in args.into_iter().enumerate() {
        let word = arg.to_string_lossy().into_owned();
        let word = match value_of.take() {
            _ if i == 0 => path(&word),
            Some(true) => list(&word),
            Some(false) => path(&word),
            None => match word.split_once('=') {
                Some(("--maps", v)) => format!("--maps={}", list(v)),
                Some(("--out", v)) => format!("--out={}", path(v)),
                _ => {
                    value_of = match word.as_str() {
                        "--maps" => Some(true),
                        "--out" => Some(false),
                        _ => None,
                    };
                    word
                }
            },
        };
        words.push(word);
    }
    words.join(" ")
}

/// `path` as a record names it: relative to `here` (the folder the command ran in) when it lies
/// under it, so that the record reruns from there and names no folder of this machine;
/// otherwise as given. A link on the way (a temporary folder behind one) is seen through.
pub(super) fn as_run(path: &Path, here: Option<&Path>) -> String {
    let given = path.to_string_lossy().into_owned();
    let Some(here) = here.filter(|_| path.is_absolute()) else {
        return given;
    };
    let under = |p: &Path, h: &Path| {
        p.strip_prefix(h)
            .ok()
            .map(|r| r.to_string_lossy().into_owned())
    };
    let seen_through = || {
        under(
            &std::fs::canonicalize(path).ok()?,
            &std::fs::canonicalize(here).ok()?,
        )
    };
    match under(path, here).or_else(seen_through) {
        Some(r) if r.is_empty() => ".".into(),
        Some(r) => r,
        None => given,
    }
}

/// Refuse an output folder that already holds an experiment's results (results.json,
/// summary.md, figures), before any run: writing over them would mix another experiment's
/// stale figures with these results.
pub(super) fn fresh(out: &Path) -> Result<()> {
    let Ok(entries) = std::fs::read_dir(out) else {
        return Ok(());
    };
    let old: Vec<String> = entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| {
            n == "results.json" || n == "summary.md" || n.ends_with(".svg") || n.ends_with(".png")
        })
        .collect();
    if let Some(first) = old.iter().min() {
        anyhow::bail!(
            "the output folder {} already holds results ({first}{}); give a new --out, or remove them first",
            out.display(),
            if old.len() > 1 {
                format!(" and {} more", old.len() - 1)
            } else {
                String::new()
            }
        );
    }
    Ok(())
}

/// Create `out` and fail now, not after hours of runs, if nothing can be written there. The
/// probe is created exclusively under an unguessable name (a planted link is never followed).
pub(super) fn writable(out: &Path) -> Result<()> {
    if let Ok(m) = std::fs::symlink_metadata(out) {
        if m.file_type().is_symlink() && std::fs::metadata(out).is_err() {
            let to = std::fs::read_link(out).unwrap_or_default();
            anyhow::bail!(
                "the output folder {} is a symbolic link to {}, which does not exist; create that folder or give another --out",
                out.display(),
                to.display()
            );
        }
    }
    std::fs::create_dir_all(out)
        .with_context(|| format!("cannot create the output folder {}", out.display()))?;
    hiirl::store::temp_file_in(out, "hiirl-write-test", None)
        .with_context(|| format!("cannot write to the output folder {}", out.display()))?;
    Ok(())
}

/// The hold of one experiment (or merge, or shard) on what it writes into its output folder:
/// an exclusive lock on `.NAME.lock` there, which the kernel drops when the process ends (so a
/// lock file left by a killed run is taken over, not refused). Released when dropped.
pub(super) struct Reserved {
    _file: std::fs::File,
}

/// Reserve `what` (`results`, `shard-K-of-N`) in `out` (a folder [`writable`] made) for this
/// process, or refuse: another experiment writing the same files there would overwrite them.
pub(super) fn reserve(out: &Path, what: &str) -> Result<Reserved> {
    use std::io::{Read, Seek, Write};
    let path = out.join(format!(".{what}.lock"));
    let mut file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .create(true)
        .truncate(false)
        .custom_flags_nofollow()
        .open(&path)
        .with_context(|| format!("cannot make the lock file {}", path.display()))?;
    match file.try_lock() {
        Ok(()) => {}
        Err(std::fs::TryLockError::WouldBlock) => {
            let mut pid = String::new();
            let _ = file.read_to_string(&mut pid);
            let pid = pid.trim();
            anyhow::bail!(
                "another hiirl experiment{} is writing its {what} into {} (it holds {}); wait for it to end, or give another --out",
                if pid.is_empty() { String::new() } else { format!(" (PID {pid})") },
                out.display(),
                path.display()
            );
        }
        // A file system without locks: go on, as sessions do.
        Err(std::fs::TryLockError::Error(_)) => {}
    }
    let _ = file.set_len(0);
    let _ = file.rewind();
    let _ = write!(file, "{}", std::process::id());
    Ok(Reserved { _file: file })
}

/// Open without following a link at the last component (`O_NOFOLLOW`), where there is one.
trait NoFollow {
    fn custom_flags_nofollow(&mut self) -> &mut Self;
}

impl NoFollow for std::fs::OpenOptions {
    fn custom_flags_nofollow(&mut self) -> &mut Self {
        #[cfg(unix)]
        {
            use std::os::unix::fs::OpenOptionsExt;
            self.custom_flags(libc::O_NOFOLLOW)
        }
        #[cfg(not(unix))]
        {
            self
        }
    }
}

/// Write `text` to `path` atomically (a temporary file, then a rename).
fn write(path: &Path, text: String) -> Result<()> {
    Ok(hiirl::store::write_atomic(path, text.as_bytes())?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// H1: the write probe is created exclusively: a link planted at the name the old probe
    /// used (`.hiirl-write-test-PID`) is not written through.
    #[cfg(unix)]
    #[test]
    fn the_write_probe_follows_no_planted_link() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim.txt");
        std::fs::write(&victim, "precious").unwrap();
        let out = dir.path().join("out");
        std::fs::create_dir(&out).unwrap();
        let planted = out.join(format!(".hiirl-write-test-{}", std::process::id()));
        std::os::unix::fs::symlink(&victim, &planted).unwrap();
        writable(&out).unwrap();
        assert_eq!(std::fs::read_to_string(&victim).unwrap(), "precious");
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 1);
    }

    /// M1: a folder reserved for results is refused to a second hold until the first ends; a
    /// lock file left by a dead process does not block.
    #[test]
    fn a_reserved_folder_is_refused_until_released() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join(".results.lock"), "4000000000").unwrap();
        let held = reserve(dir.path(), "results").unwrap();
        let err = reserve(dir.path(), "results").err().unwrap().to_string();
        let pid = format!("(PID {})", std::process::id());
        assert!(
            err.contains("another hiirl experiment") && err.contains(&pid),
            "{err}"
        );
        let shard = reserve(dir.path(), "shard-0-of-2").unwrap();
        drop((held, shard));
        reserve(dir.path(), "results").unwrap();
    }

    fn words(s: &str) -> Vec<std::ffi::OsString> {
        s.split(' ').map(std::ffi::OsString::from).collect()
    }

    #[test]
    fn a_recorded_command_names_paths_under_where_it_ran_relatively() {
        let here = Path::new("/w/repo");
        let cases = [
            (
                "/w/repo/target/release/hiirl experiment --maps /w/repo/maps/a.ron,maps/b.ron,/elsewhere/c.ron --seeds 2 --out /w/repo/out/x",
                "target/release/hiirl experiment --maps maps/a.ron,maps/b.ron,/elsewhere/c.ron --seeds 2 --out out/x",
            ),
            (
                "hiirl experiment --maps=/w/repo/m.ron --out=/w/repo --net /w/repo/net",
                "hiirl experiment --maps=m.ron --out=. --net /w/repo/net",
            ),
            ("./hiirl experiment --out /tmp/o", "./hiirl experiment --out /tmp/o"),
        ];
        for (ran, want) in cases {
            assert_eq!(recorded(words(ran), Some(here)), want, "{ran}");
        }
        assert_eq!(
            recorded(words("/w/repo/h --out /w/repo/o"), None),
            "/w/repo/h --out /w/repo/o"
        );
    }
}
