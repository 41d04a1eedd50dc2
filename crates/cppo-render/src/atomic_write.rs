//! Writing output files atomically (`cppo_io::write_atomic`: a temporary file beside the
//! target, fsync, rename), so that a reader never sees half a picture and a crash leaves
//! the old file intact. This module only names the path in the render error.

use crate::error::{RenderError, Result};
use std::path::Path;

/// Writes `bytes` to `path` atomically; the error names the path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    cppo_io::write_atomic(path, bytes).map_err(|source| RenderError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reports_the_path_of_a_failed_write() {
        let path = Path::new("/nonexistent-dir-cppo-render/x.png");
        let err = write_atomic(path, b"x").unwrap_err();
        assert!(err
            .to_string()
            .contains("/nonexistent-dir-cppo-render/x.png"));
    }
}
