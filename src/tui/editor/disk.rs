//! The editor's files: a save writes the file a symlink points to (keeping its mode), notices a
//! file changed on disk since it was read, and recovery files never overwrite earlier ones.

use crate::store::sha256_hex;
use std::fs;
use std::path::{Path, PathBuf};

/// The file a save of `path` writes: the target of a symbolic link (so the link and the file it
/// names stay as they are, only the contents change), else `path` itself.
pub fn target(path: &Path) -> PathBuf {
    match fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => fs::canonicalize(path).unwrap_or(path.into()),
        _ => path.to_path_buf(),
    }
}

/// A symbolic link at `path` that leads nowhere readable (a loop, a missing target): the error
/// that says so, rather than opening it as a new map whose save would replace the link.
pub(crate) fn broken_link(path: &Path) -> Option<std::io::Error> {
    let link = fs::symlink_metadata(path).ok()?;
    if !link.file_type().is_symlink() {
        return None;
    }
    fs::metadata(path).err()
}

fn parent(p: &Path) -> PathBuf {
    p.parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
        .to_path_buf()
}

/// The hash of the file's bytes now (`None` when there is no file to read).
pub(crate) fn hash_now(path: &Path) -> Option<String> {
    fs::read(target(path)).ok().map(|b| sha256_hex(&b))
}

/// Whether the file at `path` differs from the bytes hashed as `then` (`None`: there was no
/// file): another program wrote, or created, it since.
pub(crate) fn changed_since(path: &Path, then: Option<&str>) -> bool {
    match (hash_now(path), then) {
        (Some(now), Some(then)) => now != then,
        (Some(_), None) => true,
        (None, _) => false,
    }
}

/// Write `bytes` over the file at `path` (the target of a link), atomically, with the mode it
/// had.
pub(crate) fn write_map(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let to = target(path);
    let mode = fs::metadata(&to).ok().map(|m| m.permissions());
    crate::store::write_atomic_with(&to, bytes, mode).map_err(|e| e.to_string())
}

/// The recovery files beside `base` (`MAP.unsaved`, `MAP.unsaved-2`, ...) that exist now.
pub(crate) fn recovery_files(base: &Path) -> Vec<PathBuf> {
    (1..=100)
        .map(|n| numbered(base, n))
        .filter(|p| fs::symlink_metadata(p).is_ok())
        .collect()
}

/// `base` for `n = 1`, else `base-n`.
fn numbered(base: &Path, n: usize) -> PathBuf {
    if n == 1 {
        return base.to_path_buf();
    }
    let mut s = base.as_os_str().to_os_string();
    s.push(format!("-{n}"));
    PathBuf::from(s)
}

/// Keep `text` in a new recovery file: `base` (or `base-2`, `-3`... when taken: an earlier one
/// is never overwritten), else, where nothing can be written beside the map, the same name in
/// the temporary folder and then the home folder. The path written, or why none was.
pub(crate) fn keep_unsaved(base: &Path, text: &str) -> Result<PathBuf, String> {
    let mut folders = vec![parent(base)];
    folders.push(std::env::temp_dir());
    if let Some(home) = std::env::var_os("HOME") {
        folders.push(PathBuf::from(home));
    }
    keep_unsaved_in(base, text, folders)
}

/// [`keep_unsaved`] into the first of `folders` that takes it; else every folder with its
/// error, so a person knows each place that was tried.
fn keep_unsaved_in(base: &Path, text: &str, folders: Vec<PathBuf>) -> Result<PathBuf, String> {
    let name = base
        .file_name()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    let mut why = Vec::new();
    for dir in folders {
        match keep_in(&dir.join(&name), text) {
            Ok(p) => return Ok(p),
            Err(e) => why.push(format!("{}: {e}", dir.display())),
        }
    }
    Err(why.join("; "))
}

/// Write `text` to a temporary file beside `base` (created exclusively under an unguessable
/// name, so a link planted there is never written through), then link it to the first free
/// numbered name (a link never replaces an existing file).
fn keep_in(base: &Path, text: &str) -> std::io::Result<PathBuf> {
    use std::io::Write;
    let dir = parent(base);
    let name = base.file_name().unwrap_or_default().to_string_lossy();
    let mut tmp = crate::store::temp_file_in(&dir, &name, None)?;
    tmp.write_all(text.as_bytes())?;
    tmp.as_file().sync_all()?;
    for n in 1..=100 {
        let to = numbered(base, n);
        match fs::hard_link(tmp.path(), &to) {
            Ok(()) => return Ok(to),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::other(
        "100 recovery files are there already",
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// H1: a link planted at the recovery's old temporary name (`.NAME.tmp-PID`) is not
    /// written through; the recovery file is a new file of its own.
    #[cfg(unix)]
    #[test]
    fn a_planted_link_is_not_followed_by_the_recovery() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim.txt");
        fs::write(&victim, "precious").unwrap();
        let planted = dir
            .path()
            .join(format!(".m.ron.unsaved.tmp-{}", std::process::id()));
        std::os::unix::fs::symlink(&victim, &planted).unwrap();
        let kept = keep_in(&dir.path().join("m.ron.unsaved"), "the map").unwrap();
        assert_eq!(fs::read_to_string(&victim).unwrap(), "precious");
        assert_eq!(fs::read_to_string(&kept).unwrap(), "the map");
        let left: Vec<_> = fs::read_dir(dir.path()).unwrap().flatten().collect();
        assert_eq!(left.len(), 3, "the temporary file stayed: {left:?}");
    }

    /// LOW: when no folder takes the recovery, every folder tried is named with its error.
    #[test]
    fn a_lost_recovery_names_every_folder_tried() {
        let dir = tempfile::tempdir().unwrap();
        let base = dir.path().join("no").join("such").join("m.ron.unsaved");
        let first = parent(&base).display().to_string();
        let err =
            keep_unsaved_in(&base, "x", vec![parent(&base), dir.path().join("gone")]).unwrap_err();
        assert!(err.contains(&first), "{err}");
        assert!(
            err.contains(&dir.path().join("gone").display().to_string()),
            "{err}"
        );
    }
}
