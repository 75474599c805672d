//! Reading shard files: the folders and files a merge is given, each file's bytes read as a
//! map's are (capped, pipe-safe) and parsed and checked on its own.

use super::{MergeError, ShardFile, MAX_SHARD_BYTES, SHARD_FORMAT, SHARD_VERSION};
use std::path::{Path, PathBuf};

/// Parse a shard file's bytes (`label` names it in errors) and check it on its own: its
/// format, its checksum, and every number that anything is sized by.
pub fn parse_shard(bytes: &[u8], label: &str) -> Result<ShardFile, MergeError> {
    let not = |why: String| MergeError::NotShard {
        path: label.to_string(),
        why,
    };
    let v: serde_json::Value = serde_json::from_slice(bytes).map_err(|e| not(e.to_string()))?;
    let (format, version) = (v.get("format"), v.get("version"));
    match (format.and_then(|f| f.as_str()), version.and_then(|v| v.as_u64())) {
        (Some(SHARD_FORMAT), Some(v)) if v == u64::from(SHARD_VERSION) => {}
        (Some(SHARD_FORMAT), Some(v)) => {
            return Err(not(format!(
                "it is shard format version {v}; this build reads version {SHARD_VERSION} (run the shard again with this build)"
            )))
        }
        (Some(f), _) => {
            return Err(not(format!(
                "its format is `{}`, not `{SHARD_FORMAT}` version {SHARD_VERSION}",
                f.escape_debug()
            )))
        }
        (None, _) => {
            return Err(not(format!(
                "it has no `format: {SHARD_FORMAT}` field (an experiment's results.json? merge takes the shard-K-of-N.json files)"
            )))
        }
    }
    let shard: ShardFile = serde_json::from_value(v).map_err(|e| not(e.to_string()))?;
    if shard.content_hash() != shard.checksum {
        return Err(not(
            "its checksum does not match its content (the file was edited or damaged after it was written); run the shard again".to_string(),
        ));
    }
    shard.check().map_err(not)?;
    Ok(shard)
}

/// The shard files in `paths`: each a shard file, or a folder whose `shard-*-of-*.json` files
/// are all taken (in name order).
pub fn read_shards(paths: &[PathBuf]) -> Result<Vec<(PathBuf, ShardFile)>, MergeError> {
    let io = |p: &Path, source| MergeError::Io {
        path: p.display().to_string(),
        source,
    };
    let mut files = Vec::new();
    for p in paths {
        if p.is_dir() {
            let mut mine: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| io(p, e))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|f| {
                    f.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
                        n.starts_with("shard-") && n.contains("-of-") && n.ends_with(".json")
                    })
                })
                .collect();
            if mine.is_empty() {
                return Err(MergeError::NoShard(p.display().to_string()));
            }
            mine.sort();
            files.extend(mine);
        } else {
            files.push(p.clone());
        }
    }
    files
        .into_iter()
        .map(|f| {
            let bytes = read_shard_bytes(&f)?;
            let shard = parse_shard(&bytes, &f.display().to_string())?;
            Ok((f, shard))
        })
        .collect()
}

/// A shard file's bytes, read as a map is: a regular file or a pipe, at most
/// [`MAX_SHARD_BYTES`], a FIFO without a writer and a device refused at once.
fn read_shard_bytes(f: &Path) -> Result<Vec<u8>, MergeError> {
    use crate::world::map_file::read::{read_bounded, Refused};
    let not = |why: String| MergeError::NotShard {
        path: f.display().to_string(),
        why,
    };
    read_bounded(f, MAX_SHARD_BYTES).map_err(|e| match e {
        Refused::Io(source) => MergeError::Io {
            path: f.display().to_string(),
            source,
        },
        Refused::NotAFile(what) => not(format!("it is {what}, not a file")),
        Refused::TooBig => not(format!(
            "it is larger than the limit of {MAX_SHARD_BYTES} bytes (64 MiB)"
        )),
        Refused::EmptyPipe => {
            not("it is a pipe that gave no data (a named pipe that nothing writes to?)".into())
        }
    })
}
