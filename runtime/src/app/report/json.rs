//! A small JSON writer for the data the interactive pages carry inline (objects, arrays,
//! strings and numbers; no dependency), safe to place inside an HTML `<script>` element.

use std::fmt::Write as _;

/// A JSON value under construction: the text written so far.
#[derive(Debug, Default, Clone)]
pub(crate) struct Json(String);

/// A number with shortest round-trip precision (`{}` or `{:e}`, whichever is shorter), so the
/// page reads back exactly the CSV's value; `null` for a non-finite one (never written by a run).
pub(crate) fn exact(v: f64) -> String {
    if !v.is_finite() {
        return "null".into();
    }
    let (a, b) = (format!("{v}"), format!("{v:e}"));
    if b.len() < a.len() {
        b
    } else {
        a
    }
}

/// A number rounded to 7 significant digits, for plotted series (the curve and the readout
/// need no more; it halves the page's size).
pub(crate) fn short(v: f64) -> String {
    if !v.is_finite() {
        return "null".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let s = format!("{v:.6e}");
    let (mant, exp) = s.split_once('e').unwrap_or((&s, "0"));
    let mant = if mant.contains('.') {
        mant.trim_end_matches('0').trim_end_matches('.')
    } else {
        mant
    };
    let e = if exp == "0" { String::new() } else { format!("e{exp}") };
    let sh = format!("{mant}{e}");
    // the plain form when it is no longer (0.5 rather than 5e-1)
    let plain = format!("{}", sh.parse::<f64>().unwrap_or(v));
    if plain.len() <= sh.len() {
        plain
    } else {
        sh
    }
}

/// A JSON string literal; `<`, `>` and `&` are escaped too, so the text can never close the
/// `<script>` element it sits in.
pub(crate) fn string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            '<' | '>' | '&' => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c if (c as u32) < 0x20 => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// A JSON array of already-written values.
pub(crate) fn array<I: IntoIterator<Item = String>>(items: I) -> String {
    let mut s = String::from("[");
    for (k, v) in items.into_iter().enumerate() {
        if k > 0 {
            s.push(',');
        }
        s.push_str(&v);
    }
    s.push(']');
    s
}

impl Json {
    /// An empty object, to be filled with [`Json::field`].
    pub(crate) fn object() -> Json {
        Json(String::new())
    }

    /// Adds the field `key` with the already-written value `value`.
    pub(crate) fn field(mut self, key: &str, value: impl Into<String>) -> Json {
        if !self.0.is_empty() {
            self.0.push(',');
        }
        self.0.push_str(&string(key));
        self.0.push(':');
        self.0.push_str(&value.into());
        self
    }

    /// The object's text.
    pub(crate) fn done(self) -> String {
        format!("{{{}}}", self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip_or_round_to_seven_digits() {
        for v in [0.1, 1.0 / 3.0, 1e-300, -2.5e17, std::f64::consts::TAU, 0.0] {
            assert_eq!(exact(v).parse::<f64>().unwrap(), v);
        }
        assert_eq!(exact(f64::NAN), "null");
        assert_eq!(short(0.5), "0.5");
        assert_eq!(short(1.0 / 3.0), "0.3333333");
        assert_eq!(short(1.234567891e-13), "1.234568e-13");
        assert_eq!(short(-12345678.0), "-12345680");
        assert_eq!(short(-1.2345678e17), "-1.234568e17");
        assert_eq!(short(0.0), "0");
        let v = std::f64::consts::E;
        assert!((short(v).parse::<f64>().unwrap() - v).abs() < 1e-6 * v);
    }

    #[test]
    fn strings_cannot_close_the_script_element() {
        assert_eq!(string("a\"b</script>\n"), "\"a\\\"b\\u003c/script\\u003e\\n\"");
        let o = Json::object().field("k", array([exact(1.0), string("x")])).done();
        assert_eq!(o, "{\"k\":[1,\"x\"]}");
    }
}
