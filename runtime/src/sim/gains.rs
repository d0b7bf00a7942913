//! The tracking law's gains from its poles: the coefficients of the error dynamics
//! e^(K) + Σ w_j e^(j) = 0 that the dynamic feedback imposes on the CP error (Eqs. 41, 42).

use crate::error::{InputError, Result};

/// Gains w_0..w_{K−1} of s^K + Σ w_j s^j = Π (s − p_i) for real poles (Eqs. 41, 42).
pub fn gains_from_poles(poles: &[f64], k: usize) -> Result<Vec<f64>> {
    let poles: Vec<f64> = match poles.len() {
        1 => vec![poles[0]; k],
        m if m == k => poles.to_vec(),
        m => {
            return Err(InputError::InvalidParameter {
                field: "track.poles".into(),
                message: format!("give one pole for all {k} or exactly {k} poles, got {m}"),
            }
            .into())
        }
    };
    for (i, &p) in poles.iter().enumerate() {
        if !(p.is_finite() && p < 0.0) {
            return Err(InputError::InvalidParameter {
                field: format!("track.poles[{i}]"),
                message: format!("must be strictly negative (left half-plane) for a stable tracking law, got {p}"),
            }
            .into());
        }
    }
    // Multiply out Π (s − p): coefficients low to high, leading 1.
    let mut c = vec![1.0];
    for &p in &poles {
        let mut next = vec![0.0; c.len() + 1];
        for (j, &cj) in c.iter().enumerate() {
            next[j + 1] += cj;
            next[j] -= p * cj;
        }
        c = next;
    }
    c.truncate(k);
    if !c.iter().all(|v| v.is_finite()) {
        return Err(InputError::InvalidParameter {
            field: "track.poles".into(),
            message: "the gains overflow (the product of the poles exceeds f64); use poles of moderate magnitude"
                .into(),
        }
        .into());
    }
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::XynrError;

    #[test]
    fn gains_are_the_coefficients_of_the_pole_polynomial() {
        // (s + 1)(s + 2)(s + 3) = s³ + 6s² + 11s + 6
        assert_eq!(gains_from_poles(&[-1.0, -2.0, -3.0], 3).unwrap(), [6.0, 11.0, 6.0]);
        // one pole for all: (s + 2)⁴ = s⁴ + 8s³ + 24s² + 32s + 16
        assert_eq!(gains_from_poles(&[-2.0], 4).unwrap(), [16.0, 32.0, 24.0, 8.0]);
    }

    #[test]
    fn bad_poles_name_the_field() {
        let field = |r: Result<Vec<f64>>| match r {
            Err(XynrError::Input(InputError::InvalidParameter { field, .. })) => field,
            other => panic!("expected an error, got {other:?}"),
        };
        assert_eq!(field(gains_from_poles(&[-1.0, -2.0], 3)), "track.poles");
        assert_eq!(field(gains_from_poles(&[-1.0, 0.5, -2.0], 3)), "track.poles[1]");
        assert_eq!(field(gains_from_poles(&[f64::NAN], 3)), "track.poles[0]");
        assert_eq!(field(gains_from_poles(&[-1e62], 5)), "track.poles");
    }
}
