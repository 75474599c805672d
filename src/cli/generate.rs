//! `hiirl generate`: write a generated world (`hiirl::world::generate`) to a map file.

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use hiirl::world::generate::{generate, Family, SIZE};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The world families (`hiirl::world::generate::Family`).
#[derive(Debug, Clone, Copy, ValueEnum)]
enum FamilyArg {
    /// Mud blobs on an open field, no walls, no bottleneck; stars every 6th state of the
    /// start's route, as a person marks them.
    Open,
    /// Mud zones above a wall belt whose single gap every route takes; the star is the gap.
    Gated,
    /// 3x3 rooms joined by doors (2 more than a tree needs, so there are loops), mud inside;
    /// the stars are the doors the start's route takes.
    Rooms,
    /// A maze with loops (several routes) and mud in its corridors; stars every 6th state of
    /// the start's route.
    Maze,
    /// Sand (cost 2), mud (5) and swamp (10) on an open field; stars every 6th state.
    Classes,
    /// A short corridor through a mud strip beside a longer plain detour, 2 apart in cost;
    /// the test starts where that trade-off decides; stars every 6th state.
    #[value(name = "tworoutes")]
    TwoRoutes,
}

/// Generate a map nobody tuned (deterministic in the seed) and write it to a map file.
#[derive(Debug, Args)]
pub struct GenerateArgs {
    /// The family of worlds.
    #[arg(value_enum)]
    family: FamilyArg,
    /// The seed of every random choice (the same seed gives the same file).
    #[arg(long)]
    seed: u64,
    /// Columns x rows, each from 8 to 64.
    #[arg(long, default_value = "16x16", value_parser = size_flag)]
    size: (usize, usize),
    /// The map file to write: a new one (an existing file is refused unless --force).
    #[arg(long)]
    out: PathBuf,
    /// Replace an existing regular file at --out (links, pipes, devices and folders are
    /// refused even so).
    #[arg(long)]
    force: bool,
}

/// Parse `COLSxROWS` with both in [`SIZE`].
fn size_flag(s: &str) -> Result<(usize, usize), String> {
    let bad = || {
        format!(
            "`{s}` is not COLSxROWS with both from {} to {}",
            SIZE.start(),
            SIZE.end()
        )
    };
    let (c, r) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (c, r): (usize, usize) = (
        c.trim().parse().map_err(|_| bad())?,
        r.trim().parse().map_err(|_| bad())?,
    );
    if SIZE.contains(&c) && SIZE.contains(&r) {
        Ok((c, r))
    } else {
        Err(bad())
    }
}

/// Generate and write the map.
pub fn run(args: GenerateArgs) -> Result<ExitCode> {
    let family = match args.family {
        FamilyArg::Open => Family::Open,
        FamilyArg::Gated => Family::Gated,
        FamilyArg::Rooms => Family::Rooms,
        FamilyArg::Maze => Family::Maze,
        FamilyArg::Classes => Family::Classes,
        FamilyArg::TwoRoutes => Family::TwoRoutes,
    };
    let (cols, rows) = args.size;
    let text = generate(family, args.seed, cols, rows)?;
    write_out(&args.out, text.as_bytes(), args.force)?;
    println!(
        "wrote {} ({} {cols}x{rows}, seed {})",
        args.out.display(),
        family.name(),
        args.seed
    );
    Ok(ExitCode::SUCCESS)
}

/// Write the map to `out`: a new file, or with `force` over a regular file (its mode kept);
/// never through or over a link, a pipe, a device or a folder.
fn write_out(out: &Path, bytes: &[u8], force: bool) -> Result<()> {
    let shown = out.display();
    match std::fs::symlink_metadata(out) {
        Ok(m) if m.is_file() && force => {
            hiirl::store::write_atomic_with(out, bytes, Some(m.permissions()))
                .with_context(|| format!("writing {shown}"))?;
        }
        Ok(m) if m.is_file() => anyhow::bail!(
            "{shown} already exists; give --force to replace it, or another --out"
        ),
        Ok(m) => anyhow::bail!(
            "{shown} is {}, not a regular file; generate writes only regular files: give another --out",
            kind(&m.file_type())
        ),
        Err(_) => hiirl::store::write_new(out, bytes).map_err(|e| match e {
            hiirl::store::StoreError::Io { ref source, .. }
                if source.kind() == std::io::ErrorKind::AlreadyExists =>
            {
                anyhow::anyhow!("{shown} was made by another program meanwhile; not replaced")
            }
            e => anyhow::Error::new(e).context(format!("writing {shown}")),
        })?,
    }
    Ok(())
}

/// What a file that is not a regular one is, in words.
fn kind(t: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return "a named pipe (FIFO)";
        }
        if t.is_block_device() || t.is_char_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    if t.is_symlink() {
        "a symbolic link"
    } else if t.is_dir() {
        "a folder"
    } else {
        "something else"
    }
}
