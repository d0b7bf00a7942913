//! The `[[plan.keep_out]]` entries of a scenario file: circles (`center`, `radius`) and
//! axis-aligned boxes (`min`, `max`), each key checked with an error that names it and says what
//! is valid (whether a zone holds the start or the goal is checked with the plan).

use crate::error::Result;
use crate::plan::keep_out::Zone;
use crate::validate::invalid;
use toml::{Table, Value};

const HELP: &str = "a zone is a circle, center = [x, y] and radius = r, or a box, min = [x, y] and max = [x, y] (m)";

/// Parses every `[[plan.keep_out]]` table.
pub(crate) fn parse(tables: &[Table]) -> Result<Vec<Zone>> {
    tables.iter().enumerate().map(|(i, t)| zone(i, t)).collect()
}

fn zone(i: usize, t: &Table) -> Result<Zone> {
    let field = |k: &str| format!("plan.keep_out[{i}].{k}");
    if let Some(k) = t
        .keys()
        .find(|k| !["center", "radius", "min", "max"].contains(&k.as_str()))
    {
        return Err(invalid(field(k), format!("unknown key; {HELP}")));
    }
    let has = |k: &str| t.contains_key(k);
    match (has("center") || has("radius"), has("min") || has("max")) {
        (true, true) => Err(invalid(
            format!("plan.keep_out[{i}]"),
            format!("mixes a circle's keys with a box's; {HELP}"),
        )),
        (false, false) => Err(invalid(format!("plan.keep_out[{i}]"), format!("is empty; {HELP}"))),
        (true, false) => {
            let center = point(&field("center"), t.get("center"))?;
            let radius = number(&field("radius"), t.get("radius"))?;
            if radius <= 0.0 {
                return Err(invalid(
                    field("radius"),
                    format!("must be a positive number of metres, got {radius}"),
                ));
            }
            Ok(Zone::Circle { center, radius })
        }
        (false, true) => {
            let (min, max) = (point(&field("min"), t.get("min"))?, point(&field("max"), t.get("max"))?);
            for (a, name) in [(0, "x"), (1, "y")] {
                if max[a] <= min[a] {
                    return Err(invalid(
                        field("max"),
                        format!(
                            "its {name} = {} must exceed min's {name} = {}: a box needs a positive width and height",
                            max[a], min[a]
                        ),
                    ));
                }
            }
            Ok(Zone::Box { min, max })
        }
    }
}

fn number(field: &str, v: Option<&Value>) -> Result<f64> {
    let x = match v {
        Some(Value::Float(f)) => *f,
        Some(Value::Integer(k)) => *k as f64,
        Some(other) => return Err(invalid(field, format!("must be a number (m), got {other}"))),
        None => return Err(invalid(field, format!("missing; {HELP}"))),
    };
    if !x.is_finite() {
        return Err(invalid(field, format!("must be a finite number (m), got {x}")));
    }
    Ok(x)
}

fn point(field: &str, v: Option<&Value>) -> Result<[f64; 2]> {
    match v {
        Some(Value::Array(xy)) if xy.len() == 2 => Ok([
            number(&format!("{field}[0]"), xy.first())?,
            number(&format!("{field}[1]"), xy.get(1))?,
        ]),
        Some(other) => Err(invalid(field, format!("must be a point [x, y] (m), got {other}"))),
        None => Err(invalid(field, format!("missing; {HELP}"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        let t: Table = text.parse().unwrap();
        parse(&[t]).unwrap_err().to_string()
    }

    #[test]
    fn each_bad_zone_names_its_field() {
        for (text, field, says) in [
            ("", "plan.keep_out[0]", "is empty"),
            ("center = [0, 0]\nradius = 1\nmin = [0, 0]", "plan.keep_out[0]", "mixes"),
            ("center = [0, 0]\nradius = 0", "plan.keep_out[0].radius", "positive"),
            ("center = [0, 0]\nradius = -1", "plan.keep_out[0].radius", "positive"),
            ("center = [0, 0]", "plan.keep_out[0].radius", "missing"),
            ("center = [0, nan]\nradius = 1", "plan.keep_out[0].center[1]", "finite"),
            (
                "min = [0, 0]\nmax = [1, 0]",
                "plan.keep_out[0].max",
                "positive width and height",
            ),
            ("min = [0, 0]\nmax = [-1, 1]", "plan.keep_out[0].max", "must exceed"),
            ("min = [0, 0]\nmax = 3", "plan.keep_out[0].max", "point [x, y]"),
            ("side = 3", "plan.keep_out[0].side", "unknown key"),
        ] {
            let e = err(text);
            assert!(e.contains(field) && e.contains(says), "{text:?}: {e}");
        }
        let t: Table = "min = [0, 1]\nmax = [2, 3.5]".parse().unwrap();
        assert_eq!(
            parse(&[t]).unwrap(),
            vec![Zone::Box {
                min: [0.0, 1.0],
                max: [2.0, 3.5]
            }]
        );
    }
}
