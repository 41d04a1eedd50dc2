//! One module per subcommand.

pub mod conformance;
pub mod render;
pub mod simulate;
