//! One module per subcommand.

pub mod bench;
pub mod conformance;
pub mod render;
pub mod simulate;
