//! The input checks every layer shares: finiteness, lengths and positivity, each failing with
//! an error that names the quantity. The input checks return the input layer's error
//! ([`InputError`]); `?` lifts it into [`XynrError`] where a caller's other failures lie in other
//! layers.

use crate::error::{InputError, MapError};
use crate::error::{Result, XynrError};

/// The result of an input check.
type Checked<T> = std::result::Result<T, InputError>;

/// A slice handed to a generic routine (integrator, plant state) must have `expected` values.
pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Checked<()> {
    if expected != got {
        return Err(InputError::WrongLength {
            what,
            expected,
            got,
            n: None,
        });
    }
    Ok(())
}

/// Every value must be finite; the error names the first that is not, with its index.
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Checked<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(InputError::NonFinite {
            what,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

// Slices handed to the flat maps: lengths for n links, finiteness on every call.

/// A slice sized by the number of links n must have `expected` values (the error names n).
pub(crate) fn check_len_for(what: &'static str, n: usize, v: &[f64], expected: usize) -> Checked<()> {
    if v.len() != expected {
        return Err(InputError::WrongLength {
            what,
            n: Some(n),
            expected,
            got: v.len(),
        });
    }
    Ok(())
}

/// Checks the two axes of a jet pair (x and y) against one length sized by n; the error
/// reports the shorter of the two.
pub(crate) fn check_axis_pair(what: &'static str, n: usize, x: &[f64], y: &[f64], expected: usize) -> Checked<()> {
    if x.len() != expected || y.len() != expected {
        return Err(InputError::WrongLength {
            what,
            n: Some(n),
            expected,
            got: x.len().min(y.len()),
        });
    }
    Ok(())
}

/// Checks a slice length and that every entry is finite.
pub(crate) fn check_input(what: &'static str, n: usize, v: &[f64], expected: usize) -> Checked<()> {
    check_len_for(what, n, v, expected)?;
    // the branch-free pass on every call; the search for the culprit only when one exists
    if all_finite(v) {
        Ok(())
    } else {
        check_finite(what, v)
    }
}

/// True when every value is finite, in one branch-free pass over the bits: a value is infinite
/// or NaN exactly when its exponent bits are all ones. The flags are OR-ed, which (unlike a
/// floating-point sum, whose additions LLVM may not reorder) vectorises and has no latency
/// chain. This runs on every call of every map, where a per-element branch or a chain of
/// dependent additions costs as much as a small generated function.
#[inline]
pub(crate) fn all_finite(v: &[f64]) -> bool {
    nonfinite_flags(v) == 0
}

/// Non-zero when some value of `v` is infinite or NaN. OR-ing the flags of several slices and
/// testing the result once checks them all with one branch.
///
/// A value is non-finite exactly when its exponent field is all ones; adding one unit of the
/// exponent's lowest bit to the masked exponent then carries into the sign bit, and only then.
/// So each value costs an AND, an ADD and an OR, all lane-wise (two values per SSE2 operation,
/// no compare, no shuffle), and the sign bit of the OR is the answer. Comparing the masked
/// exponent with all ones instead makes LLVM emit 32-bit compares and shuffles to build 64-bit
/// masks, three times the instructions (BENCHMARKS.md, "Checked calls").
#[inline]
pub(crate) fn nonfinite_flags(v: &[f64]) -> u64 {
    const EXP: u64 = 0x7ff0_0000_0000_0000;
    const EXP_ULP: u64 = 0x0010_0000_0000_0000;
    const SIGN: u64 = 0x8000_0000_0000_0000;
    v.iter().fold(0, |acc, x| acc | ((x.to_bits() & EXP) + EXP_ULP)) & SIGN
}

/// Returns `Overflow` when any value is non-finite (outputs must never carry NaN).
pub(crate) fn check_output(what: &'static str, v: &[f64]) -> Result<()> {
    if all_finite(v) {
        Ok(())
    } else {
        Err(MapError::Overflow { what }.into())
    }
}

// Scenario fields: the error names the field as written in the TOML file.

/// An `InvalidParameter` error for a scenario field.
pub(crate) fn invalid(field: impl Into<String>, message: impl Into<String>) -> XynrError {
    invalid_field(field, message).into()
}

/// [`invalid`]'s error before it is lifted into [`XynrError`].
fn invalid_field(field: impl Into<String>, message: impl Into<String>) -> InputError {
    InputError::InvalidParameter {
        field: field.into(),
        message: message.into(),
    }
}

/// A scenario field must be a finite number.
pub(crate) fn field_finite(field: &str, v: f64) -> Checked<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(invalid_field(field, format!("must be a finite number, got {v}")))
    }
}

/// A scenario field must be finite and positive.
pub(crate) fn field_positive(field: &str, v: f64) -> Checked<f64> {
    field_finite(field, v)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(invalid_field(field, format!("must be positive, got {v}")))
    }
}

/// A scenario list must have `want` finite entries; `what` says what they are.
pub(crate) fn field_len(field: &str, v: &[f64], want: usize, n: usize, what: &str) -> Checked<()> {
    if v.len() != want {
        return Err(invalid_field(
            field,
            format!(
                "needs {want} values ({what}) for n = {n} passive links, got {}",
                v.len()
            ),
        ));
    }
    for (i, &x) in v.iter().enumerate() {
        field_finite(&format!("{field}[{i}]"), x)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_check_names_what_failed() {
        assert!(
            matches!(field_positive("robot.passive[0].mass", 0.0), Err(InputError::InvalidParameter { field, .. }) if field == "robot.passive[0].mass")
        );
        assert!(
            matches!(field_positive("m", f64::NAN), Err(InputError::InvalidParameter { message, .. }) if message.contains("finite"))
        );
        assert!(field_positive("m", 1e-300).is_ok());
        assert_eq!(
            check_len("state", 3, 4),
            Err(InputError::WrongLength {
                what: "state",
                expected: 3,
                got: 4,
                n: None
            })
        );
        assert!(check_len("state", 3, 3).is_ok());
        assert!(matches!(
            check_finite("theta", &[0.0, f64::INFINITY, f64::NAN]),
            Err(InputError::NonFinite {
                what: "theta",
                index: 1,
                ..
            })
        ));
        assert!(check_finite("theta", &[0.0, -1.0]).is_ok());
    }

    #[test]
    fn the_carry_test_flags_exactly_the_non_finite_values() {
        let finite = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
        ];
        for x in finite {
            assert_eq!(nonfinite_flags(&[x]), 0, "{x:e}");
        }
        assert_eq!(nonfinite_flags(&finite), 0);
        for bad in [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001),
        ] {
            assert_ne!(nonfinite_flags(&[bad]), 0, "{bad:e}");
            let mut v = finite.to_vec();
            v.insert(4, bad);
            assert_ne!(nonfinite_flags(&v), 0, "{bad:e} among finite values");
        }
        assert_eq!(nonfinite_flags(&[]), 0);
    }
}
