//! Writing output files atomically (`cppo_io::write_atomic`: a temporary file beside the
//! target, fsync, rename), so a reader never sees half a figure and a failed run leaves the
//! previous file intact. This module only names the path in the plot error.

use crate::error::{PlotError, Result};
use std::path::Path;

/// Writes `bytes` to `path` atomically; the error names the path.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    cppo_io::write_atomic(path, bytes).map_err(|source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_the_path_of_a_failed_write() {
        let path = Path::new("/nonexistent-dir-cppo-plot/x.png");
        let err = write_atomic(path, b"x").unwrap_err();
        assert!(err.to_string().contains("/nonexistent-dir-cppo-plot/x.png"));
    }
}
