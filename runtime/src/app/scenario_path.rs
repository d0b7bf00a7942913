//! The `[plan.path]` section of a scenario file: `kind = "line"` or `through = [[x, y], ...]`,
//! each key checked with an error that names it and says what is valid (the points' agreement
//! with the start's and goal's CP_n is checked when planning, where those are known).

use crate::error::Result;
use crate::plan::path::PathShape;
use crate::validate::invalid;
use toml::{Table, Value};

/// The keys of `[plan.path]`.
const KEYS: [&str; 2] = ["kind", "through"];

const HELP: &str = "give kind = \"line\" (CP_n on the segment from the start's CP_n to the goal's) or through = [[x, y], ...] (a curve through these CP_n points, the first the start's, the last the goal's)";

/// Parses `[plan.path]` (the table as written).
pub(crate) fn parse(table: &Table) -> Result<PathShape> {
    if let Some(key) = table.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(invalid(
            format!("plan.path.{key}"),
            format!("unknown key; [plan.path] takes {}: {HELP}", KEYS.join(" or ")),
        ));
    }
    match (table.get("kind"), table.get("through")) {
        (Some(_), Some(_)) => Err(invalid("plan.path", format!("gives both kind and through; {HELP}"))),
        (None, None) => Err(invalid("plan.path", format!("is empty; {HELP}"))),
        (Some(Value::String(k)), None) if k == "line" => Ok(PathShape::Line),
        (Some(other), None) => Err(invalid(
            "plan.path.kind",
            format!("must be \"line\", got {other}; for a curve give through = [[x, y], ...] instead"),
        )),
        (None, Some(v)) => through(v).map(PathShape::Through),
    }
}

/// `through = [[x, y], ...]`: a list of number pairs (their count, finiteness and spacing are
/// checked with the plan, which names the same fields).
fn through(v: &Value) -> Result<Vec<[f64; 2]>> {
    let Value::Array(items) = v else {
        return Err(invalid(
            "plan.path.through",
            format!("must be a list of [x, y] points (m), got {v}"),
        ));
    };
    items
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let pair = match p {
                Value::Array(xy) if xy.len() == 2 => xy,
                _ => {
                    return Err(invalid(
                        format!("plan.path.through[{i}]"),
                        format!("must be a point [x, y] of two numbers (m), got {p}"),
                    ))
                }
            };
            let num = |a: usize| -> Result<f64> {
                match &pair[a] {
                    Value::Float(f) => Ok(*f),
                    Value::Integer(k) => Ok(*k as f64),
                    other => Err(invalid(
                        format!("plan.path.through[{i}][{a}]"),
                        format!("must be a number (m), got {other}"),
                    )),
                }
            };
            Ok([num(0)?, num(1)?])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        parse(&text.parse::<Table>().unwrap()).unwrap_err().to_string()
    }

    #[test]
    fn each_bad_section_names_its_field() {
        for (text, field, says) in [
            ("", "plan.path", "is empty"),
            ("kind = \"line\"\nthrough = [[0, 0], [1, 1]]", "plan.path", "both"),
            ("kind = \"spline\"", "plan.path.kind", "must be \"line\""),
            ("kind = 3", "plan.path.kind", "must be \"line\""),
            ("shape = \"line\"", "plan.path.shape", "unknown key"),
            ("through = 3", "plan.path.through", "list of [x, y]"),
            ("through = [[0, 0], [1]]", "plan.path.through[1]", "two numbers"),
            ("through = [[0, 0], [1, \"a\"]]", "plan.path.through[1][1]", "number"),
        ] {
            let e = err(text);
            assert!(e.contains(field) && e.contains(says), "{text:?}: {e}");
        }
        assert_eq!(
            parse(&"kind = \"line\"".parse::<Table>().unwrap()).unwrap(),
            PathShape::Line
        );
        assert_eq!(
            parse(&"through = [[0, 0.5], [1, 2]]".parse::<Table>().unwrap()).unwrap(),
            PathShape::Through(vec![[0.0, 0.5], [1.0, 2.0]])
        );
    }
}
