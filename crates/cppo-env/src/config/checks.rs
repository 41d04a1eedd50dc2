//! The checks several sections' validations share; each error names the field it was given.

use super::error::ConfigError;

/// `[min, max]` with `lo <= min <= max <= hi`, both finite.
pub(super) fn check_range(field: &str, r: [f64; 2], lo: f64, hi: f64) -> Result<(), ConfigError> {
    if !(r[0].is_finite() && r[1].is_finite() && lo <= r[0] && r[0] <= r[1] && r[1] <= hi) {
        return Err(ConfigError::invalid(
            field,
            &format!("[min, max] with {lo} <= min <= max <= {hi}"),
            r,
        ));
    }
    Ok(())
}

/// A finite number `>= 0`.
pub(super) fn check_finite_nonneg(field: &str, v: f64) -> Result<(), ConfigError> {
    if !(v.is_finite() && v >= 0.0) {
        return Err(ConfigError::invalid(field, "a finite number >= 0", v));
    }
    Ok(())
}

/// A finite number `> 0`.
pub(super) fn check_positive(field: &str, v: f64) -> Result<(), ConfigError> {
    if !(v.is_finite() && v > 0.0) {
        return Err(ConfigError::invalid(field, "a finite number > 0", v));
    }
    Ok(())
}
