//! # cppo-io
//!
//! The file I/O that every cppo crate shares, in one place so that each concept behaves the
//! same everywhere:
//!
//! * [`atomic`]: the one atomic file write (temporary file in the same folder, fsync,
//!   rename, folder fsync), used for every result, checkpoint, figure and picture;
//! * [`toml_error`] (feature `toml`): parse a TOML config into a typed struct, with errors
//!   that name the bad field's path, its line and column, on one line;
//! * [`csv_table`] (feature `csv`): CSV rows written and read through the `csv` crate, so
//!   quoting on write and unquoting on read are symmetric.
//!
//! The crate depends on no other cppo crate.

pub mod atomic;
#[cfg(feature = "csv")]
pub mod csv_table;
#[cfg(feature = "toml")]
pub mod toml_error;

pub use atomic::{rename_durably, sync_dir, write_atomic};
