//! The input checks every layer shares: finiteness, lengths and positivity, each failing with
//! an error that names the quantity.

use crate::error::{Result, XynrError};

/// A physical parameter must be finite and positive; `field` is the scenario field it came from.
pub fn check_positive(field: String, value: f64) -> Result<()> {
    if !value.is_finite() {
        return Err(XynrError::InvalidParameter { field, message: format!("must be a finite number, got {value}") });
    }
    if value <= 0.0 {
        return Err(XynrError::InvalidParameter { field, message: format!("must be positive, got {value}") });
    }
    Ok(())
}

/// A slice handed to a generic routine (integrator, plant state) must have `expected` values.
pub fn check_len(what: &'static str, expected: usize, got: usize) -> Result<()> {
    if expected != got {
        return Err(XynrError::DimensionMismatch { what, expected, got });
    }
    Ok(())
}

/// Every value must be finite; the error names the first that is not, with its index.
pub fn check_finite(what: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(XynrError::NonFinite { what, index, value: values[index] }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_check_names_what_failed() {
        assert!(matches!(check_positive("robot.passive[0].mass".into(), 0.0), Err(XynrError::InvalidParameter { field, .. }) if field == "robot.passive[0].mass"));
        assert!(matches!(check_positive("m".into(), f64::NAN), Err(XynrError::InvalidParameter { message, .. }) if message.contains("finite")));
        assert!(check_positive("m".into(), 1e-300).is_ok());
        assert_eq!(check_len("state", 3, 4), Err(XynrError::DimensionMismatch { what: "state", expected: 3, got: 4 }));
        assert!(check_len("state", 3, 3).is_ok());
        assert!(matches!(check_finite("theta", &[0.0, f64::INFINITY, f64::NAN]), Err(XynrError::NonFinite { what: "theta", index: 1, .. })));
        assert!(check_finite("theta", &[0.0, -1.0]).is_ok());
    }
}
