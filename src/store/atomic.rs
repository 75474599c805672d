//! Atomic writes: a temporary file in the same folder, fsync, rename.

use super::{io_err, StoreError};
use std::fs::{self, File};
use std::io::Write;
use std::path::Path;

/// The folder `path` lies in: its parent, or `.` for a bare file name.
pub(super) fn parent_dir(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Write `bytes` to `path` atomically: a temporary file in the same folder, fsync, rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    write_atomic_with(path, bytes, None)
}

/// [`write_atomic`], the file getting `mode` (the permissions of the file it replaces, say)
/// before it takes the name. Temporary files of this name left by processes that are gone (a
/// `kill -9` mid-write) are removed first.
pub fn write_atomic_with(
    path: &Path,
    bytes: &[u8],
    mode: Option<fs::Permissions>,
) -> Result<(), StoreError> {
    let dir = parent_dir(path);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    sweep_orphans(dir, &name);
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
        if let Some(mode) = mode {
            fs::set_permissions(&tmp, mode)?;
        }
        fs::rename(&tmp, path)?;
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
        Ok::<(), std::io::Error>(())
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(io_err(path, e));
    }
    Ok(())
}

/// Remove `.NAME.tmp-PID` files in `dir` whose process is gone: the orphans of writes that
/// were killed before their rename. Returns how many were removed.
pub fn sweep_orphans(dir: &Path, name: &str) -> usize {
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    let prefix = format!(".{name}.tmp-");
    entries
        .flatten()
        .filter(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            n.strip_prefix(&prefix)
                .and_then(|pid| pid.parse::<u32>().ok())
                .is_some_and(|pid| pid != std::process::id() && !super::lock::alive(pid))
        })
        .filter(|e| fs::remove_file(e.path()).is_ok())
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parent_dir_of_a_bare_name_is_the_current_folder() {
        assert_eq!(parent_dir(Path::new("a.ron")), Path::new("."));
        assert_eq!(parent_dir(Path::new("saves/a.ron")), Path::new("saves"));
        assert_eq!(parent_dir(Path::new("/a.ron")), Path::new("/"));
    }
}
