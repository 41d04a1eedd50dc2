//! Text without system fonts: DejaVu Sans is compiled into the binary and registered with
//! plotters' `ab_glyph` text renderer, so PNGs carry readable text on bare machines.

use crate::error::{PlotError, Result};
use plotters::style::FontStyle;
use std::sync::OnceLock;

/// Font family name used by every text style of the figures.
pub const FONT_FAMILY: &str = "sans-serif";

/// Registers the embedded font once per process (plotters keeps a global font table).
pub fn ensure_registered() -> Result<()> {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    let ok = *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, dejavu::sans::regular())
            .is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_font_registers() {
        ensure_registered().unwrap();
        ensure_registered().unwrap();
    }
}
