//! Reading a map file's bytes (and a shard's and a session's): a regular file or a pipe, capped,
//! never hanging on a pipe; a session only from a regular file.

use crate::world::{limits, MapError};
use std::path::Path;

/// Read at most [`limits::MAX_MAP_BYTES`] of a regular file or a pipe, refusing anything else.
pub(super) fn read_capped(path: &Path, label: &str) -> Result<Vec<u8>, MapError> {
    let cap = limits::MAX_MAP_BYTES;
    read_bounded(path, cap).map_err(|e| {
        let invalid = |msg: String| MapError::Invalid {
            path: label.to_string(),
            msg,
        };
        match e {
            Refused::Io(source) => MapError::Io {
                path: label.to_string(),
                source,
            },
            Refused::NotAFile(what) => invalid(format!(
                "the map path is {what}, not a map file; give a regular file or a pipe"
            )),
            Refused::TooBig => invalid(format!(
                "the map file is larger than the limit of {cap} bytes (4 MiB)"
            )),
            Refused::EmptyPipe => invalid(
                "the map path is a pipe that gave no data (a named pipe that nothing writes to?)"
                    .to_string(),
            ),
        }
    })
}

/// Why [`read_bounded`] refused a path.
#[derive(Debug)]
pub enum Refused {
    /// Opening or reading failed.
    Io(std::io::Error),
    /// The path is a directory (`"a directory"`), a device or socket, or (for [`read_regular`])
    /// a pipe.
    NotAFile(&'static str),
    /// More than the cap.
    TooBig,
    /// A pipe that gave nothing (a FIFO without a writer reads as end of file at once).
    EmptyPipe,
}

/// The bytes of a regular file or a pipe, at most `cap` of them: the one careful read of every
/// file hiirl reads (maps, shards). A FIFO without a writer does not block, and a device such as
/// `/dev/zero` is refused before any byte is read.
pub fn read_bounded(path: &Path, cap: u64) -> Result<Vec<u8>, Refused> {
    use std::io::Read;
    let file = open_without_blocking(path).map_err(Refused::Io)?;
    let meta = file.metadata().map_err(Refused::Io)?;
    let pipe = is_pipe(&meta.file_type());
    if !meta.is_file() && !pipe {
        return Err(Refused::NotAFile(if meta.is_dir() {
            "a directory"
        } else {
            "a device or socket"
        }));
    }
    if meta.is_file() && meta.len() > cap {
        return Err(Refused::TooBig);
    }
    restore_blocking(&file).map_err(Refused::Io)?;
    let mut bytes = Vec::new();
    file.take(cap + 1)
        .read_to_end(&mut bytes)
        .map_err(Refused::Io)?;
    if bytes.len() as u64 > cap {
        return Err(Refused::TooBig);
    }
    if pipe && bytes.is_empty() {
        return Err(Refused::EmptyPipe);
    }
    Ok(bytes)
}

/// The bytes of a regular file, at most `cap` of them, for a file no pipe may stand for (a
/// session, read again under its lock and saved beside itself). The path is `stat`ed before it is
/// opened, so a named pipe or a device is refused without being opened.
pub fn read_regular(path: &Path, cap: u64) -> Result<Vec<u8>, Refused> {
    use std::io::Read;
    let meta = std::fs::metadata(path).map_err(Refused::Io)?;
    if !meta.is_file() {
        return Err(Refused::NotAFile(if meta.is_dir() {
            "a directory"
        } else if is_pipe(&meta.file_type()) {
            "a pipe"
        } else {
            "a device or socket"
        }));
    }
    if meta.len() > cap {
        return Err(Refused::TooBig);
    }
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| f.take(cap + 1).read_to_end(&mut bytes))
        .map_err(Refused::Io)?;
    if bytes.len() as u64 > cap {
        return Err(Refused::TooBig);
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
