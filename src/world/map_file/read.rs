//! Reading a map file's bytes: a regular file or a pipe, capped, never hanging on a pipe.

use crate::world::{limits, MapError};
use std::path::Path;

/// Read at most [`limits::MAX_MAP_BYTES`] of a regular file or a pipe, refusing anything else.
pub(super) fn read_capped(path: &Path, label: &str) -> Result<Vec<u8>, MapError> {
    use std::io::Read;
    let io = |source| MapError::Io {
        path: label.to_string(),
        source,
    };
    let invalid = |msg: String| MapError::Invalid {
        path: label.to_string(),
        msg,
    };
    let cap = limits::MAX_MAP_BYTES;
    let too_big = || {
        invalid(format!(
            "the map file is larger than the limit of {cap} bytes (4 MiB)"
        ))
    };
    let file = open_without_blocking(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    let pipe = is_pipe(&meta.file_type());
    if !meta.is_file() && !pipe {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "a device or socket"
        };
        return Err(invalid(format!(
            "the map path is {what}, not a map file; give a regular file or a pipe"
        )));
    }
    if meta.is_file() && meta.len() > cap {
        return Err(too_big());
    }
    restore_blocking(&file).map_err(io)?;
    let mut bytes = Vec::new();
    file.take(cap + 1).read_to_end(&mut bytes).map_err(io)?;
    if bytes.len() as u64 > cap {
        return Err(too_big());
    }
    if pipe && bytes.is_empty() {
        return Err(invalid(
            "the map path is a pipe that gave no data (a named pipe that nothing writes to?)"
                .to_string(),
        ));
    }
    Ok(bytes)
}

/// Open for reading without waiting for a writer: opening a named pipe blocks until one
/// appears, unless `O_NONBLOCK` is given.
#[cfg(unix)]
fn open_without_blocking(path: &Path) -> std::io::Result<std::fs::File> {
    use std::os::unix::fs::OpenOptionsExt;
    std::fs::OpenOptions::new()
        .read(true)
        .custom_flags(libc::O_NONBLOCK)
        .open(path)
}

#[cfg(not(unix))]
fn open_without_blocking(path: &Path) -> std::io::Result<std::fs::File> {
    std::fs::File::open(path)
}

/// Clear `O_NONBLOCK` again, so reads of a pipe whose writer is slow wait for its data (a pipe
/// with no writer at all reads as end of file).
#[cfg(unix)]
fn restore_blocking(file: &std::fs::File) -> std::io::Result<()> {
    use std::os::fd::AsRawFd;
    let fd = file.as_raw_fd();
    // SAFETY: `fd` is an open descriptor owned by `file` for the whole call; F_GETFL and
    // F_SETFL only read and set its status flags.
    let flags = unsafe { libc::fcntl(fd, libc::F_GETFL) };
    if flags < 0 {
        return Err(std::io::Error::last_os_error());
    }
    // SAFETY: as above.
    if unsafe { libc::fcntl(fd, libc::F_SETFL, flags & !libc::O_NONBLOCK) } < 0 {
        return Err(std::io::Error::last_os_error());
    }
    Ok(())
}

#[cfg(not(unix))]
fn restore_blocking(_file: &std::fs::File) -> std::io::Result<()> {
    Ok(())
}

#[cfg(unix)]
fn is_pipe(ft: &std::fs::FileType) -> bool {
    use std::os::unix::fs::FileTypeExt;
    ft.is_fifo()
}

#[cfg(not(unix))]
fn is_pipe(_ft: &std::fs::FileType) -> bool {
    false
}
