//! Writing a file atomically: readers see either the old file or the whole new one, and a
//! crash at any moment leaves one of the two on disk.
//!
//! The bytes go to a uniquely named temporary file in the target's folder (a rename is
//! atomic only within one file system), which is fsynced and then renamed over the target;
//! the folder is fsynced last so that the rename itself survives a power cut. On error the
//! temporary file is removed. [`tempfile`] provides the unique name (`create_new`, no race
//! between two processes writing the same target) and the clean-up.

use std::io::{self, Write};
use std::path::Path;

/// The folder a relative or absolute `path` lives in (`.` for a bare file name).
fn parent_dir(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// Writes `bytes` to `path` atomically (see the module docs). The error is the I/O error
/// alone; callers add the path in their own error type.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let dir = parent_dir(path);
    let name = path
        .file_name()
        .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "the path has no file name"))?;
    // A hidden name beside the target, so a listing of the folder shows whose it is.
    let mut tmp = tempfile::Builder::new()
        .prefix(&format!(".{}.", name.to_string_lossy()))
        .suffix(".tmp")
        .tempfile_in(dir)?;
    tmp.write_all(bytes)?;
    tmp.as_file().sync_all()?;
    // On failure the returned temporary file is dropped, which removes it.
    tmp.persist(path).map_err(|e| e.error)?;
    // The new file is in place already; a folder that cannot be synced (some network and
    // Windows file systems) loses durability of the rename only, so this is not an error.
    let _ = sync_dir(dir);
    Ok(())
}

/// Renames `from` to `to` (files or folders) and fsyncs the folder of `to`, so that the
/// rename is durable. Used for swapping a checkpoint folder in.
pub fn rename_durably(from: &Path, to: &Path) -> io::Result<()> {
    std::fs::rename(from, to)?;
    let _ = sync_dir(parent_dir(to));
    Ok(())
}

/// Fsyncs folder `dir`, which persists the renames and creations in it. A no-op where
/// folders cannot be opened as files (not unix).
pub fn sync_dir(dir: &Path) -> io::Result<()> {
    #[cfg(unix)]
    {
        std::fs::File::open(dir)?.sync_all()
    }
    #[cfg(not(unix))]
    {
        let _ = dir;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("cppo-io-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn writes_and_replaces_without_leaving_temporary_files() {
        let dir = scratch("replace");
        let path = dir.join("out.bin");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("out.bin")]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_write_keeps_the_old_file_and_leaves_no_temporary_file() {
        let dir = scratch("fail");
        // The target is a non-empty folder: the rename over it fails after the temporary
        // file was written.
        let target = dir.join("taken");
        std::fs::create_dir_all(target.join("inside")).unwrap();
        assert!(write_atomic(&target, b"x").is_err());
        assert!(target.join("inside").is_dir());
        let n = std::fs::read_dir(&dir).unwrap().count();
        assert_eq!(n, 1, "a temporary file was left behind");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_missing_folder_is_an_error_not_a_panic() {
        let err = write_atomic(Path::new("/nonexistent-dir-cppo-io/x.png"), b"x").unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::NotFound);
    }

    #[test]
    fn two_writers_of_one_target_never_share_a_temporary_file() {
        // A fixed temporary name (`out.tmp`) would let one writer rename the other's
        // half-written file into place; every reader here must see one whole payload.
        let dir = scratch("race");
        let path = dir.join("out.bin");
        let payloads: Vec<Vec<u8>> = (0..4u8).map(|k| vec![k; 64 * 1024]).collect();
        std::thread::scope(|s| {
            for p in &payloads {
                let path = &path;
                s.spawn(move || {
                    for _ in 0..20 {
                        write_atomic(path, p).unwrap();
                    }
                });
            }
        });
        let got = std::fs::read(&path).unwrap();
        assert!(payloads.contains(&got));
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn rename_durably_moves_folders() {
        let dir = scratch("rename");
        std::fs::create_dir_all(dir.join("a")).unwrap();
        rename_durably(&dir.join("a"), &dir.join("b")).unwrap();
        assert!(dir.join("b").is_dir() && !dir.join("a").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
