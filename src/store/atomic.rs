//! Atomic writes: a temporary file in the same folder, fsync, rename.
//!
//! Every temporary file is created exclusively (`O_CREAT|O_EXCL`, which never follows a link)
//! under a name with random letters after the PID (`.NAME.tmp-PID-XXXXXXXX`), so nobody can
//! plant a link at the name beforehand and have another file written through it.

use super::{io_err, StoreError};
use std::fs::{self, File};
use std::io::Write;
use std::path::Path;
use tempfile::NamedTempFile;

/// The folder `path` lies in: its parent, or `.` for a bare file name.
pub(super) fn parent_dir(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// A new, empty temporary file in `dir` named `.{name}.tmp-PID-XXXXXXXX`, created exclusively
/// (an existing file or link at the name is never opened). `mode` is its permissions (default:
/// 0666 less the umask, as a plain create gives).
pub fn temp_file_in(
    dir: &Path,
    name: &str,
    mode: Option<&fs::Permissions>,
) -> std::io::Result<NamedTempFile> {
    let prefix = format!(".{name}.tmp-{}-", std::process::id());
    let mut b = tempfile::Builder::new();
    b.prefix(&prefix).rand_bytes(8);
    if let Some(mode) = mode.cloned().or_else(plain_mode) {
        b.permissions(mode);
    }
    b.tempfile_in(dir)
}

/// The mode a plain `File::create` asks for (0666, less the umask), not tempfile's 0600: a
/// map or a result written anew is as readable as any other file the user makes.
fn plain_mode() -> Option<fs::Permissions> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        Some(fs::Permissions::from_mode(0o666))
    }
    #[cfg(not(unix))]
    {
        None
    }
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
    place(path, bytes, mode, false)
}

/// Write `bytes` to `path` only if nothing (no file, link, pipe or device) is there: the name
/// is taken atomically, so a file made meanwhile is not replaced either.
pub fn write_new(path: &Path, bytes: &[u8]) -> Result<(), StoreError> {
    place(path, bytes, None, true)
}

/// The writer of [`write_atomic_with`] and [`write_new`]: `keep` refuses an existing name.
fn place(
    path: &Path,
    bytes: &[u8],
    mode: Option<fs::Permissions>,
    keep: bool,
) -> Result<(), StoreError> {
    let dir = parent_dir(path);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    sweep_orphans(dir, &name);
    let result = (|| {
        let mut tmp = temp_file_in(dir, &name, mode.as_ref())?;
        tmp.write_all(bytes)?;
        tmp.as_file().sync_all()?;
        if let Some(mode) = mode {
            // The umask narrowed the mode the file was created with.
            tmp.as_file().set_permissions(mode)?;
        }
        if keep {
            tmp.persist_noclobber(path).map_err(|e| e.error)?;
        } else {
            tmp.persist(path).map_err(|e| e.error)?;
        }
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
        Ok::<(), std::io::Error>(())
    })();
    result.map_err(|e| io_err(path, e))
}

/// The PID in the name of a temporary file `.NAME.tmp-PID` (earlier builds) or
/// `.NAME.tmp-PID-XXXXXXXX` of `name`, if `file` is one.
fn temp_pid(name: &str, file: &str) -> Option<u32> {
    let rest = file.strip_prefix(&format!(".{name}.tmp-"))?;
    rest.split('-').next()?.parse().ok()
}

/// Remove the temporary files of `name` in `dir` whose process is gone: the orphans of writes
/// that were killed before their rename. Returns how many were removed.
pub fn sweep_orphans(dir: &Path, name: &str) -> usize {
    let Ok(entries) = fs::read_dir(dir) else {
        return 0;
    };
    entries
        .flatten()
        .filter(|e| {
            temp_pid(name, &e.file_name().to_string_lossy())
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

    /// H1: a link planted at the temporary name the old writer used (`.NAME.tmp-PID`) is
    /// neither written through nor renamed into place.
    #[cfg(unix)]
    #[test]
    fn a_planted_link_at_the_temporary_name_is_not_followed() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim.txt");
        fs::write(&victim, "precious").unwrap();
        let planted = dir
            .path()
            .join(format!(".a.ron.tmp-{}", std::process::id()));
        std::os::unix::fs::symlink(&victim, &planted).unwrap();
        let path = dir.path().join("a.ron");
        write_atomic(&path, b"the map").unwrap();
        assert_eq!(fs::read_to_string(&victim).unwrap(), "precious");
        assert!(!fs::symlink_metadata(&path)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(fs::read_to_string(&path).unwrap(), "the map");
    }

    /// Temporary names differ from one write to the next and hold the PID for the sweep.
    #[test]
    fn temporary_names_are_unguessable_and_name_the_pid() {
        let dir = tempfile::tempdir().unwrap();
        let a = temp_file_in(dir.path(), "m.ron", None).unwrap();
        let b = temp_file_in(dir.path(), "m.ron", None).unwrap();
        assert_ne!(a.path(), b.path());
        let n = a.path().file_name().unwrap().to_string_lossy().to_string();
        assert_eq!(temp_pid("m.ron", &n), Some(std::process::id()));
        assert_eq!(temp_pid("m.ron", ".m.ron.tmp-12"), Some(12));
    }

    /// `write_new` never replaces what is there, a dangling link included.
    #[cfg(unix)]
    #[test]
    fn write_new_refuses_an_existing_name() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.ron");
        fs::write(&path, "mine").unwrap();
        assert!(write_new(&path, b"new").is_err());
        assert_eq!(fs::read_to_string(&path).unwrap(), "mine");
        let link = dir.path().join("l.ron");
        std::os::unix::fs::symlink(dir.path().join("nowhere"), &link).unwrap();
        assert!(write_new(&link, b"new").is_err());
        assert!(!dir.path().join("nowhere").exists());
        write_new(&dir.path().join("b.ron"), b"new").unwrap();
        assert_eq!(fs::read(dir.path().join("b.ron")).unwrap(), b"new");
        assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 3);
    }
}
