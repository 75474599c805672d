//! One process per session: an advisory lock on `NAME.ron.lock`, and the sweep of temporary
//! files that a killed or failed save of the same session left behind.
//!
//! The lock is `std::fs::File::try_lock` (an exclusive `flock` on Unix), held for as long as a
//! process has the session loaded or saves to it; the kernel drops it when the process dies, so
//! a kill -9 never leaves a session locked. The lock file itself stays (removing it would race).

use super::StoreError;
use std::fs::{self, File, OpenOptions};
use std::path::{Path, PathBuf};

/// An exclusive hold on one session file; released when dropped.
#[derive(Debug)]
pub struct SessionLock {
    _file: File,
    session: PathBuf,
}

/// The lock file of the session at `session`: `NAME.ron.lock` beside it.
pub fn lock_path(session: &Path) -> PathBuf {
    let mut name = session.file_name().unwrap_or_default().to_os_string();
    name.push(".lock");
    session.with_file_name(name)
}

impl SessionLock {
    /// Lock the session at `session`. `Ok(None)` when no lock file can be made there (a
    /// read-only or missing folder: nothing can be saved there either); a session another
    /// process holds is [`StoreError::Busy`], and a lock file that exists but cannot be opened
    /// is [`StoreError::Invalid`].
    pub fn acquire(session: &Path) -> Result<Option<SessionLock>, StoreError> {
        let lpath = lock_path(session);
        let file = match OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&lpath)
            .or_else(|_| File::open(&lpath))
        {
            Ok(f) => f,
            // A lock file that is there but cannot be opened may be another process's hold:
            // going on unlocked could let two processes share the session.
            Err(e) if fs::symlink_metadata(&lpath).is_ok() => {
                return Err(StoreError::Invalid {
                    path: session.display().to_string(),
                    msg: format!(
                        "its lock file {} cannot be opened ({e}), so it cannot be held against other hiirl processes; fix the lock file's permissions or remove it",
                        lpath.display()
                    ),
                })
            }
            // No lock file and none can be made (a read-only folder): nothing can be saved
            // there either.
            Err(_) => return Ok(None),
        };
        // A few short retries: between fork and exec a child process of this one (a test
        // harness, a shell-out) briefly shares every open file description, and with it a lock
        // that this process has just released.
        let mut tries = 0;
        let locked = loop {
            match file.try_lock() {
                Err(fs::TryLockError::WouldBlock) if tries < 10 => {
                    tries += 1;
                    std::thread::sleep(std::time::Duration::from_millis(30));
                }
                other => break other,
            }
        };
        match locked {
            Ok(()) => Ok(Some(SessionLock {
                _file: file,
                session: session.to_path_buf(),
            })),
            Err(fs::TryLockError::WouldBlock) => Err(StoreError::Busy {
                path: session.display().to_string(),
                lock: lpath.display().to_string(),
            }),
            // A file system without locks: go on unlocked rather than refuse every save.
            Err(fs::TryLockError::Error(_)) => Ok(None),
        }
    }

    /// Whether this lock is the one of the session at `session`.
    pub fn covers(&self, session: &Path) -> bool {
        same_file_path(&self.session, session)
    }
}

fn same_file_path(a: &Path, b: &Path) -> bool {
    if a == b {
        return true;
    }
    match (
        a.parent().map(fs::canonicalize),
        b.parent().map(fs::canonicalize),
    ) {
        (Some(Ok(pa)), Some(Ok(pb))) => pa == pb && a.file_name() == b.file_name(),
        _ => false,
    }
}

/// Make sure `held` is the lock of `session`: keep it if it is, else take that lock (the old
/// one is released only once the new one is held).
pub fn ensure(held: &mut Option<SessionLock>, session: &Path) -> Result<(), StoreError> {
    if held.as_ref().is_some_and(|l| l.covers(session)) {
        return Ok(());
    }
    if let Some(new) = SessionLock::acquire(session)? {
        *held = Some(new);
    }
    Ok(())
}

/// Whether process `pid` is alive (on Linux through /proc; elsewhere assume it is).
pub(super) fn alive(pid: u32) -> bool {
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
}

/// The PID in a temporary file name of the session `stem`, if `name` is one:
/// `.STEM.weights-PID.tmp`, `.STEM.ron.tmp-PID` or `.STEM.<16 hex>.safetensors.tmp-PID`, or
/// one of these (`.STEM.weights.tmp-PID-XXXXXXXX` too) with random letters after the PID.
pub fn temp_pid(stem: &str, name: &str) -> Option<u32> {
    let rest = name
        .strip_prefix('.')?
        .strip_prefix(stem)?
        .strip_prefix('.')?;
    if let Some(pid) = rest
        .strip_prefix("weights-")
        .and_then(|r| r.strip_suffix(".tmp"))
    {
        return pid.parse().ok();
    }
    let (file, pid) = rest.rsplit_once(".tmp-")?;
    let ok = file == "ron"
        || file == "weights"
        || file
            .strip_suffix(".safetensors")
            .is_some_and(is_weights_name);
    if ok {
        // `PID` (earlier builds) or `PID-XXXXXXXX` (store::atomic's unguessable names).
        pid.split('-').next()?.parse().ok()
    } else {
        None
    }
}

/// Whether `hash_part` is the 16 hex digits of a weights file name.
fn is_weights_name(hash_part: &str) -> bool {
    hash_part.len() == 16 && hash_part.bytes().all(|b| b.is_ascii_hexdigit())
}

/// Whether `name` is a weights file of the session `stem` (`STEM.<16 hex>.safetensors`).
pub fn is_weights_of(stem: &str, name: &str) -> bool {
    name.strip_prefix(stem)
        .and_then(|r| r.strip_prefix('.'))
        .and_then(|r| r.strip_suffix(".safetensors"))
        .is_some_and(is_weights_name)
}

/// Remove the stale temporary files of the session `stem` in `dir`: those of a process that is
/// gone, and, when this process holds the session's lock (so no other save of it can be
/// running), all of them. Returns how many were removed.
pub fn sweep_temps(dir: &Path, stem: &str, locked: bool) -> usize {
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        if let Some(pid) = temp_pid(stem, &name) {
            if (locked || !alive(pid)) && fs::remove_file(entry.path()).is_ok() {
                removed += 1;
            }
        }
    }
    removed
}

/// Remove the weights files of the session `STEM.ron` in `dir` other than `keep` (left by a save
/// killed between writing its weights and its RON). Only called under the session's lock, and
/// skipped when another file of the same stem (`STEM.bak`...) might own such weights too.
pub fn sweep_weights(dir: &Path, stem: &str, keep: &str) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    let names: Vec<String> = entries
        .flatten()
        .map(|e| e.file_name().to_string_lossy().to_string())
        .collect();
    let ours = |n: &str| {
        n == format!("{stem}.ron") || n == format!("{stem}.ron.lock") || is_weights_of(stem, n)
    };
    let shared = names
        .iter()
        .any(|n| n.strip_prefix(stem).is_some_and(|r| r.starts_with('.')) && !ours(n));
    if shared {
        return;
    }
    let named = named_elsewhere(dir, &format!("{stem}.ron"));
    for name in names {
        if name != keep && is_weights_of(stem, &name) && !named.iter().any(|t| t.contains(&name)) {
            let _ = fs::remove_file(dir.join(name));
        }
    }
}

/// The texts of the files in `dir` but `except` that may be sessions naming weights (a copy of
/// a session's RON, `NAME.bak`...): every regular file that is not weights, a lock or a
/// temporary file, up to the session size limit. A weights file one of them names is never
/// removed: the copy would lose its weights for good.
pub fn named_elsewhere(dir: &Path, except: &str) -> Vec<String> {
    let Ok(entries) = fs::read_dir(dir) else {
        return Vec::new();
    };
    entries
        .flatten()
        .filter(|e| {
            let name = e.file_name().to_string_lossy().to_string();
            name != except
                && !name.starts_with('.')
                && !name.ends_with(".safetensors")
                && !name.ends_with(".lock")
                && e.metadata().is_ok_and(|m| {
                    m.is_file() && m.len() <= crate::world::limits::MAX_SESSION_BYTES
                })
        })
        .filter_map(|e| fs::read(e.path()).ok())
        .map(|b| String::from_utf8_lossy(&b).into_owned())
        .collect()
}
