//! One module per subcommand (and `demo`, the GIF and panels `reproduce` writes).

pub mod bench;
pub mod config;
pub mod conformance;
pub mod demo;
pub mod eval;
pub mod render;
pub mod reproduce;
pub mod simulate;
pub mod train;
