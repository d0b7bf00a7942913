//! An f64 written exactly as `format!("{v:?}")` writes it, without `core::fmt`: the CSV rows'
//! number format at a fraction of its cost.
//!
//! Why: a run's CSV row is 40-odd floats, and through `write!("{v:?},")` their formatting was
//! 63 % of `xynr run`'s instructions, twice the closed loop's own (BENCHMARKS.md, "where a CSV
//! row's time goes"). `ryu` computes the same shortest round-trip digits as the standard
//! library (the shortest decimal that parses back to the same f64, the closest to it where
//! several are shortest) and writes them in the same notation (`1.0`, `0.0001`, `-0.0`,
//! `1234567.5`, `1e16`, `1.5e-7`, `5e-324`, `NaN`, `inf`), with two exceptions, which this
//! module rewrites:
//!
//! - 1e-5 <= |v| < 1e-4: ryu writes `0.0000123`, `{:?}` `1.23e-5` (its plain notation covers
//!   1e-4 <= |v| < 1e16 only);
//! - a value exactly halfway between two shortest candidates (1216432673889988.25): ryu takes
//!   the even last digit (…988.2), `{:?}` rounds half up (…988.3).
//!
//! The output must stay byte-identical to the standard library's, because the paper's CSVs are
//! compared across versions: the tests check it on random bit patterns, exact ties, every
//! power of two and of ten with their neighbours, subnormals, both zeros and the non-finite.

/// Appends `v` to `out` exactly as `write!(out, "{v:?}")` would.
pub(crate) fn push_f64(out: &mut String, v: f64) {
    let mut buffer = ryu::Buffer::new();
    // ryu writes NaN, the infinities, both zeros and every other value as `{:?}` does, except
    // in the two cases below (the tests check it), so those are the only ones rewritten
    let text = buffer.format(v);
    let abs = v.abs();
    let band = (1e-5..1e-4).contains(&abs);
    if !(band || may_be_tie(abs)) {
        out.push_str(text);
        return;
    }
    if v.is_sign_negative() {
        out.push('-');
    }
    let (mut digits, mut len, mut point) = shortest_digits(text.trim_start_matches('-'));
    if is_tie_below(abs, &digits[..len], point) {
        round_up(&mut digits, &mut len, &mut point);
    }
    let digits = &digits[..len];
    if (1e-4..1e16).contains(&abs) {
        push_decimal(out, digits, point);
    } else {
        push_exponential(out, digits, point);
    }
}

/// v = m·2^e with m odd, for a positive finite v.
fn odd_mantissa(v: f64) -> (u64, i32) {
    let bits = v.to_bits();
    let (biased, fraction) = ((bits >> 52) & 0x7ff, bits & ((1u64 << 52) - 1));
    let (mantissa, exponent) = if biased == 0 {
        (fraction, -1074i32)
    } else {
        (fraction | (1u64 << 52), biased as i32 - 1075)
    };
    let zeros = mantissa.trailing_zeros().min(63);
    (mantissa >> zeros, exponent + zeros as i32)
}

/// Whether `v` can lie exactly halfway between two shortest candidates ([`is_tie_below`]).
/// Such a midpoint N·10^f (N odd) equals v = m·2^e only for e = f; the candidate 5·10^f away
/// round-trips only if half an ulp, at most 2^(f−1), reaches it, which needs f <= −2; and
/// m·5^(−f) = N < 10^18 needs −f <= 25. So outside −30 <= e <= −1 (kept wide) no tie exists,
/// which saves the check for almost every value (a CSV's values have e far below −30).
fn may_be_tie(v: f64) -> bool {
    v.is_finite() && v != 0.0 && (-30..=-1).contains(&odd_mantissa(v).1)
}

/// The significant digits of ryu's text for a positive finite value (at most 17, no leading or
/// trailing zeros) and the decimal point's position: value = 0.d1d2… × 10^point.
fn shortest_digits(text: &str) -> ([u8; 17], usize, i32) {
    let (mantissa, exponent) = match text.split_once('e') {
        Some((m, e)) => (m, e.parse::<i32>().unwrap_or(0)),
        None => (text, 0),
    };
    let mut digits = [0u8; 17];
    let mut len = 0;
    // digits seen before the '.' (all of them when there is none), leading zeros included
    let mut integer = 0i32;
    let mut in_fraction = false;
    let mut leading = 0i32;
    for &b in mantissa.as_bytes() {
        if b == b'.' {
            in_fraction = true;
            continue;
        }
        if !in_fraction {
            integer += 1;
        }
        if len == 0 && b == b'0' {
            leading += 1;
            continue;
        }
        // ryu never writes more than 17 significant digits
        if len < digits.len() {
            digits[len] = b;
            len += 1;
        }
    }
    while len > 1 && digits[len - 1] == b'0' {
        len -= 1;
    }
    (digits, len, integer + exponent - leading)
}

/// Whether `v` lies exactly halfway between the shortest digits `digits` (value 0.d1d2… ×
/// 10^point) and the next decimal of as many digits above them. There the two are equally
/// close and both round-trip; ryu takes the one whose last digit is even, the standard library
/// the upper one (its Dragon4 rounds half up), so the caller moves to the upper one. Exact
/// integer arithmetic: v = m·2^e with m odd equals the midpoint N·10^f (N = 10·digits + 5, odd)
/// only when e = f and m = N·5^f (f >= 0) or m·5^(−f) = N (f < 0). Happens only at 16 or 17
/// significant digits (e.g. 1216432673889988.25, which ryu writes …988.2 and `{:?}` …988.3).
fn is_tie_below(v: f64, digits: &[u8], point: i32) -> bool {
    let (odd, exponent) = odd_mantissa(v);
    let odd = u128::from(odd);
    let f = point - digits.len() as i32 - 1;
    if exponent != f {
        return false;
    }
    let below = digits.iter().fold(0u128, |acc, &d| acc * 10 + u128::from(d - b'0'));
    let midpoint = below * 10 + 5;
    let five_power = |k: u32| 5u128.checked_pow(k);
    if f >= 0 {
        five_power(f as u32).and_then(|p| midpoint.checked_mul(p)) == Some(odd)
    } else {
        five_power(f.unsigned_abs()).and_then(|p| odd.checked_mul(p)) == Some(midpoint)
    }
}

/// The digits one unit in their last place higher (a carry through nines shortens them).
fn round_up(digits: &mut [u8; 17], len: &mut usize, point: &mut i32) {
    let mut i = *len;
    while i > 0 {
        i -= 1;
        if digits[i] == b'9' {
            digits[i] = b'0';
        } else {
            digits[i] += 1;
            break;
        }
        if i == 0 {
            // all nines: 99…9 + 1 = 10…0, one place up
            digits[0] = b'1';
            *point += 1;
        }
    }
    while *len > 1 && digits[*len - 1] == b'0' {
        *len -= 1;
    }
}

/// The digits as text: they are ASCII digits, so the conversion cannot fail.
fn text(digits: &[u8]) -> &str {
    std::str::from_utf8(digits).unwrap_or_default()
}

/// `{:?}`'s plain notation: 0.00ddd, ddd.ddd or ddd000.0.
fn push_decimal(out: &mut String, digits: &[u8], point: i32) {
    let len = digits.len() as i32;
    if point <= 0 {
        out.push_str("0.");
        (0..-point).for_each(|_| out.push('0'));
        out.push_str(text(digits));
    } else if point >= len {
        out.push_str(text(digits));
        (0..point - len).for_each(|_| out.push('0'));
        out.push_str(".0");
    } else {
        let (whole, fraction) = digits.split_at(point as usize);
        out.push_str(text(whole));
        out.push('.');
        out.push_str(text(fraction));
    }
}

/// `{:?}`'s exponent notation: d.ddde-x or de16 (no '+', no leading zeros in the exponent).
fn push_exponential(out: &mut String, digits: &[u8], point: i32) {
    out.push_str(text(&digits[..1]));
    if digits.len() > 1 {
        out.push('.');
        out.push_str(text(&digits[1..]));
    }
    out.push('e');
    let exponent = point - 1;
    if exponent < 0 {
        out.push('-');
    }
    // |exponent| <= 324: three digits at most, the leading zeros skipped
    let e = exponent.unsigned_abs();
    let places = [e / 100, e / 10 % 10, e % 10];
    let first = places.iter().position(|&d| d != 0).unwrap_or(2);
    for &d in &places[first..] {
        out.push(char::from(b'0' + d as u8));
    }
}

/// Values where ryu's own text and `{:?}`'s differ or are easy to get wrong (the 1e-5 <= |v| <
/// 1e-4 band, an exact tie, -0.0, a subnormal, huge and tiny magnitudes): the writers that route
/// cells through [`push_f64`] test their output against `format!("{v:?}")` on these.
#[cfg(test)]
pub(crate) const DEBUG_TEXT_CASES: [f64; 10] = [
    0.1,
    -0.0,
    1.23e-5,
    9.99e-5,
    1_216_432_673_889_988.0 + 0.25,
    1e16,
    5e-324,
    0.75,
    1e300,
    -2.5e-7,
];

#[cfg(test)]
mod tests {
    use super::push_f64;
    use proptest::prelude::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Ours and the standard library's text of `v`, and whether they agree.
    fn check(v: f64, ours: &mut String) {
        ours.clear();
        push_f64(ours, v);
        let std = format!("{v:?}");
        assert_eq!(*ours, std, "bits {:#018x}", v.to_bits());
    }

    /// v and its neighbours: the floats one and two ulps away on either side (within the finite
    /// range), where the shortest digits and the notation's thresholds change.
    fn neighbourhood(v: f64) -> impl Iterator<Item = f64> {
        let bits = v.to_bits() as i64;
        (-2i64..=2).filter_map(move |d| {
            let b = bits.checked_add(d)?;
            let x = f64::from_bits(u64::try_from(b).ok()?);
            x.is_finite().then_some(x)
        })
    }

    #[test]
    fn the_edge_cases_are_written_as_debug_writes_them() {
        let mut s = String::new();
        let specials = [
            0.0,
            -0.0,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::MIN_POSITIVE,
            -f64::MIN_POSITIVE,
            f64::MAX,
            f64::MIN,
            f64::EPSILON,
            f64::from_bits(1),
            f64::from_bits(2),
            f64::from_bits(0x000F_FFFF_FFFF_FFFF),
            -f64::from_bits(0x0000_0000_0010_0000),
            1e16,
            9_999_999_999_999_998.0,
            1e-4,
            0.1,
            1.0 / 3.0,
            2.0 / 3.0,
            1e22,
            1e23,
            123_456_789_012_345_680.0,
            std::f64::consts::PI,
            -std::f64::consts::E,
        ];
        for v in specials {
            for x in neighbourhood(v).chain([v]) {
                check(x, &mut s);
                check(-x, &mut s);
            }
        }
        // every power of ten and of two in range, with their neighbours: the notation switches
        // at 1e-4 and 1e16, and the digits' interval is lopsided at powers of two
        for e in -325..=309 {
            let v: f64 = format!("1e{e}").parse().unwrap();
            neighbourhood(v).for_each(|x| check(x, &mut s));
        }
        for e in -1074..=1023 {
            neighbourhood(2f64.powi(e)).for_each(|x| check(x, &mut s));
        }
        for i in 0..=2000 {
            check(f64::from(i), &mut s);
            check(f64::from(i) / 8.0, &mut s);
        }
    }

    #[test]
    fn random_bit_patterns_and_values_are_written_as_debug_writes_them() {
        let mut rng = ChaCha8Rng::seed_from_u64(0x05ee_df64);
        let mut s = String::new();
        for _ in 0..300_000 {
            // every f64 with equal weight per bit pattern: all exponents, subnormals, NaNs
            check(f64::from_bits(rng.gen()), &mut s);
            // the CSV's everyday values: a few units, and tiny and huge ones
            check(rng.gen_range(-50.0..50.0), &mut s);
            check(rng.gen_range(-1.0..1.0) * 10f64.powi(rng.gen_range(-30..30)), &mut s);
            // short decimals (few significant digits), where ties between candidates are likeliest
            let digits = rng.gen_range(1..=9_999i64);
            let v: f64 = format!("{digits}e{}", rng.gen_range(-330..310)).parse().unwrap();
            check(v, &mut s);
            // subnormals of every size
            check(f64::from_bits(rng.gen_range(1..(1u64 << 52))), &mut s);
        }
    }

    /// Floats exactly halfway between two shortest candidates (…988.25 lies between …988.2 and
    /// …988.3): where ryu and the standard library round differently unless handled.
    #[test]
    fn exact_ties_between_two_shortest_candidates_round_as_debug_rounds_them() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let mut s = String::new();
        let mut ties = 0;
        for _ in 0..200_000 {
            // integers of 2^48..2^53 plus a multiple of their ulp: 16 or 17 digits, many ties
            let shift = rng.gen_range(48..53);
            let int = rng.gen_range((1u64 << shift)..(1u64 << (shift + 1)));
            let ulp = 2f64.powi(shift - 52);
            let v = int as f64 + ulp * f64::from(rng.gen_range(0..(1u32 << (52 - shift).min(8))));
            let mut digits = [0u8; 17];
            let mut buffer = ryu::Buffer::new();
            let (d, len, point) = super::shortest_digits(buffer.format_finite(v));
            digits[..len].copy_from_slice(&d[..len]);
            ties += usize::from(super::is_tie_below(v, &digits[..len], point));
            check(v, &mut s);
            check(-v, &mut s);
        }
        assert!(ties > 1000, "the generator made only {ties} ties");
        check(1216432673889988.2, &mut s);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(4096))]
        #[test]
        fn any_f64_is_written_as_debug_writes_it(bits in any::<u64>(), x in any::<f64>()) {
            let mut s = String::new();
            check(f64::from_bits(bits), &mut s);
            check(x, &mut s);
        }
    }
}
