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
    let dir = parent_dir(path);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        drop(f);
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
