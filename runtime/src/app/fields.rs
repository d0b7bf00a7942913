//! Dotted field paths into a scenario's TOML table (`plan.duration`, `robot.passive[1].rod`):
//! finding the path a short key names, reading and setting the value there. Python's
//! `Scenario.replace` and `xynr sweep --vary` both change scenarios through these, so a path
//! means the same thing in both.

use crate::error::InputError;
use toml::{Table, Value};

/// One step of a path: a table's key, or an array's index (`passive[1]`).
#[derive(Debug, Clone, PartialEq, Eq)]
enum Step {
    Key(String),
    Index(usize),
}

fn bad(path: &str, message: impl Into<String>) -> InputError {
    InputError::InvalidParameter {
        field: path.to_string(),
        message: message.into(),
    }
}

/// The steps of `path`: keys split at '.', each optionally followed by `[i]` indices.
fn steps(path: &str) -> Result<Vec<Step>, InputError> {
    let syntax = || {
        bad(
            path,
            "not a field path: write table keys joined by '.', with [i] after an array's name (for example plan.duration or robot.passive[1].rod)",
        )
    };
    let mut v = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        if key.is_empty() || !key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-') {
            return Err(syntax());
        }
        v.push(Step::Key(key.to_string()));
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(syntax)?;
            let i: usize = rest[1..close].parse().map_err(|_| syntax())?;
            v.push(Step::Index(i));
            rest = &rest[close + 1..];
            if !rest.is_empty() && !rest.starts_with('[') {
                return Err(syntax());
            }
        }
    }
    Ok(v)
}

/// Every path to a value in `t`: tables are descended, arrays are leaves, and an array of
/// tables (`robot.passive`) is listed with each element's fields (`robot.passive[0].mass`).
fn leaves(t: &Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let p = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(sub) => leaves(sub, &p, out),
            Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    if let Value::Table(sub) = x {
                        leaves(sub, &format!("{p}[{i}]"), out);
                    }
                }
            }
            _ => {}
        }
        out.push(p);
    }
}

/// The path a key names: the key itself when it has a '.' or an index (`__` counts as a dot,
/// for Python's keyword arguments), otherwise the one path in `t` that ends in it (`duration`
/// is `plan.duration`). The key's syntax is checked; whether the field exists is not (a field
/// the file leaves out, such as `plan.limits.accel`, may still be set).
pub fn resolve(t: &Table, key: &str) -> Result<String, InputError> {
    let key = key.replace("__", ".");
    if key.contains(['.', '[']) {
        steps(&key)?;
        return Ok(key);
    }
    let mut all = Vec::new();
    leaves(t, "", &mut all);
    let hits: Vec<&String> = all
        .iter()
        .filter(|p| p.as_str() == key || p.ends_with(&format!(".{key}")))
        .collect();
    match hits.as_slice() {
        [one] => Ok((*one).clone()),
        [] => Err(bad(
            &key,
            "no such field in the scenario; give its dotted path (for example sim.dt, track.poles or robot.passive[1].rod)",
        )),
        many => Err(bad(
            &key,
            format!(
                "ambiguous, the scenario has {}; give the dotted path",
                many.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", ")
            ),
        )),
    }
}

/// The value at `path` in `t`, if there is one.
pub fn get<'a>(t: &'a Table, path: &str) -> Result<Option<&'a Value>, InputError> {
    let steps = steps(path)?;
    let mut cur: Option<&Value> = None;
    for (i, s) in steps.iter().enumerate() {
        cur = match (i, s, cur) {
            (0, Step::Key(k), _) => t.get(k),
            (_, Step::Key(k), Some(Value::Table(sub))) => sub.get(k),
            (_, Step::Index(j), Some(Value::Array(a))) => a.get(*j),
            _ => None,
        };
        if cur.is_none() {
            return Ok(None);
        }
    }
    Ok(cur)
}

/// `new` adapted to the value `old` it replaces: an integer given for a float field becomes a float,
/// and a whole float for an integer field an integer (so `a:b:k` can vary either kind).
pub fn adapt(new: Value, old: Option<&Value>) -> Value {
    match (new, old) {
        (Value::Integer(i), Some(Value::Float(_))) => Value::Float(i as f64),
        (Value::Float(x), Some(Value::Integer(_))) if x.fract() == 0.0 && x.abs() < 9e15 => Value::Integer(x as i64),
        (Value::Array(a), Some(Value::Array(o))) => Value::Array(
            a.into_iter()
                .enumerate()
                .map(|(i, x)| adapt(x, o.get(i).or(o.first())))
                .collect(),
        ),
        (v, _) => v,
    }
}

/// Sets `path` in `t` to `value` (adapted to the kind of the value it replaces), creating the
/// tables on the way; `None` removes the field. An index must name an existing element.
pub fn set(t: &mut Table, path: &str, value: Option<Value>) -> Result<(), InputError> {
    let steps = steps(path)?;
    let mut root = Value::Table(std::mem::take(t));
    let result = set_in(&mut root, &steps, path, "", value);
    if let Value::Table(back) = root {
        *t = back;
    }
    result
}

/// `path` joined with one more step.
fn joined(walked: &str, s: &Step) -> String {
    match s {
        Step::Key(k) if walked.is_empty() => k.clone(),
        Step::Key(k) => format!("{walked}.{k}"),
        Step::Index(j) => format!("{walked}[{j}]"),
    }
}

/// [`set`] below `here`, reached through `walked`.
fn set_in(here: &mut Value, steps: &[Step], path: &str, walked: &str, value: Option<Value>) -> Result<(), InputError> {
    let (s, rest) = steps.split_first().expect("a path has at least one step");
    let at = if walked.is_empty() { "the scenario" } else { walked };
    match (s, here) {
        (Step::Key(k), Value::Table(sub)) => {
            if rest.is_empty() {
                match value {
                    Some(v) => {
                        let v = adapt(v, sub.get(k));
                        sub.insert(k.clone(), v);
                    }
                    None => {
                        sub.remove(k);
                    }
                }
                return Ok(());
            }
            let next = sub.entry(k.clone()).or_insert_with(|| Value::Table(Table::new()));
            set_in(next, rest, path, &joined(walked, s), value)
        }
        (Step::Index(j), Value::Array(a)) => {
            let len = a.len();
            if *j >= len {
                return Err(bad(path, format!("{at} has {len} elements, so there is no [{j}]")));
            }
            if rest.is_empty() {
                match value {
                    Some(v) => a[*j] = adapt(v, Some(&a[*j])),
                    None => {
                        a.remove(*j);
                    }
                }
                return Ok(());
            }
            set_in(&mut a[*j], rest, path, &joined(walked, s), value)
        }
        (Step::Key(k), _) => Err(bad(path, format!("{at} is not a table, so it has no field {k}"))),
        (Step::Index(j), _) => Err(bad(path, format!("{at} is not an array, so it has no element [{j}]"))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table() -> Table {
        "[plan]\nduration = 8.0\n[sim]\ndt = 0.01\n[[robot.passive]]\nrod = 1.0\n[[robot.passive]]\nrod = 2.0\nmass = 3\n"
            .parse()
            .unwrap()
    }

    #[test]
    fn short_keys_resolve_to_their_one_path() {
        let t = table();
        assert_eq!(resolve(&t, "duration").unwrap(), "plan.duration");
        assert_eq!(resolve(&t, "sim__dt").unwrap(), "sim.dt");
        assert_eq!(resolve(&t, "mass").unwrap(), "robot.passive[1].mass");
        assert!(resolve(&t, "rod").unwrap_err().to_string().contains("ambiguous"));
        assert!(resolve(&t, "nope").unwrap_err().to_string().contains("no such field"));
        assert!(resolve(&t, "plan..x")
            .unwrap_err()
            .to_string()
            .contains("not a field path"));
        assert!(resolve(&t, "a[x]").is_err());
    }

    #[test]
    fn set_keeps_the_kind_and_indexes_arrays() {
        let mut t = table();
        set(&mut t, "plan.duration", Some(Value::Integer(9))).unwrap();
        assert_eq!(get(&t, "plan.duration").unwrap(), Some(&Value::Float(9.0)));
        set(&mut t, "robot.passive[1].mass", Some(Value::Float(4.0))).unwrap();
        assert_eq!(get(&t, "robot.passive[1].mass").unwrap(), Some(&Value::Integer(4)));
        set(&mut t, "robot.passive[0].rod", Some(Value::Float(1.5))).unwrap();
        assert_eq!(get(&t, "robot.passive[0].rod").unwrap(), Some(&Value::Float(1.5)));
        // a table on the way is created; a missing element is not
        set(&mut t, "plan.limits.accel", Some(Value::Float(3.0))).unwrap();
        assert_eq!(get(&t, "plan.limits.accel").unwrap(), Some(&Value::Float(3.0)));
        let e = set(&mut t, "robot.passive[2].rod", Some(Value::Float(1.0))).unwrap_err();
        assert!(
            e.to_string()
                .contains("robot.passive has 2 elements, so there is no [2]"),
            "{e}"
        );
        let e = set(&mut t, "plan.duration.x", Some(Value::Float(1.0))).unwrap_err();
        assert!(e.to_string().contains("plan.duration is not a table"), "{e}");
        set(&mut t, "sim.dt", None).unwrap();
        assert_eq!(get(&t, "sim.dt").unwrap(), None);
        // the rest of the table is untouched
        assert_eq!(get(&t, "robot.passive[1].rod").unwrap(), Some(&Value::Float(2.0)));
    }
}
