//! Writing output files atomically: a temporary file beside the target, then a rename,
//! so that a reader never sees half a picture and a crash leaves the old file intact.

use crate::error::{RenderError, Result};
use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` through `<path>.tmp` and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let io_err = |source| RenderError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut tmp_name = path.as_os_str().to_owned();
    tmp_name.push(".tmp");
    let tmp = Path::new(&tmp_name);
    let write = || -> std::io::Result<()> {
        let mut file = std::fs::File::create(tmp)?;
        file.write_all(bytes)?;
        file.sync_all()?;
        std::fs::rename(tmp, path)
    };
    write().map_err(|e| {
        // Best effort: do not leave the temporary file behind on failure.
        let _ = std::fs::remove_file(tmp);
        io_err(e)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_replaces_without_leaving_temp_files() {
        let dir = std::env::temp_dir().join(format!("cppo-render-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("out.bin");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        assert!(!dir.join("out.bin.tmp").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn reports_the_path_of_a_failed_write() {
        let path = Path::new("/nonexistent-dir-cppo-render/x.png");
        let err = write_atomic(path, b"x").unwrap_err();
        assert!(err
            .to_string()
            .contains("/nonexistent-dir-cppo-render/x.png"));
    }
}
