//! The `[plan.optimize]` section of a scenario file: the cost (a name or a table of weights),
//! the number of free coefficients and the solver's tolerance and budget, each key checked with
//! an error that names it and says what is valid.
//!
//! The section is read as a plain TOML table rather than through serde's derive: an unknown key,
//! a misspelt cost or a weight of the wrong type then gets a message that names
//! `plan.optimize.<key>` and lists what the section accepts, instead of serde's "data did not
//! match any variant".

use crate::error::Result;
use crate::plan::optimize::{CostWeights, OptimizeSpec, MAX_EXTRA};
use crate::validate::invalid;
use toml::{Table, Value};

/// The keys of `[plan.optimize]`.
const KEYS: [&str; 4] = ["cost", "extra", "tolerance", "max_evaluations"];

/// The cost terms a weight table may name.
const COSTS: [&str; 4] = ["accel", "force", "swing", "torque"];

/// `extra` when the section does not give it: four free coefficients per axis, which halve the
/// base's acceleration effort of the paper's gravity plan (docs/optimisation.md).
const DEFAULT_EXTRA: usize = 4;

/// Range of `tolerance` (SLSQP's relative tolerance on the cost): below 1e-16 it asks for more
/// than double precision holds, above 1e-2 the "optimum" is a rough guess.
const TOLERANCE_RANGE: (f64, f64) = (1e-16, 1e-2);

/// Most `max_evaluations` accepted (each evaluation is a dual pass over every quadrature node).
const MAX_EVALUATIONS: i64 = 1_000_000;

const COST_HELP: &str =
    "use \"accel\", \"force\", \"swing\", \"torque\" or a table of non-negative weights such as { accel = 1.0, swing = 10.0 }";

/// Parses `[plan.optimize]` (the table as written) into what the optimiser is asked for.
pub(crate) fn parse(table: &Table) -> Result<OptimizeSpec> {
    if let Some(key) = table.keys().find(|k| !KEYS.contains(&k.as_str())) {
        return Err(invalid(
            format!("plan.optimize.{key}"),
            format!("unknown key; [plan.optimize] takes {}", KEYS.join(", ")),
        ));
    }
    let cost = match table.get("cost") {
        Some(v) => cost(v)?,
        None => {
            return Err(invalid(
                "plan.optimize.cost",
                format!("missing: [plan.optimize] needs the cost to minimise; {COST_HELP}"),
            ))
        }
    };
    let extra = match table.get("extra") {
        None => DEFAULT_EXTRA,
        Some(v) => integer(
            "plan.optimize.extra",
            v,
            (0, "0 (the minimal plan, not optimised)"),
            MAX_EXTRA as i64,
            "; more free coefficients lose digits in the high-order jets the flat map reads",
        )? as usize,
    };
    let mut spec = OptimizeSpec::new(cost, extra);
    if let Some(v) = table.get("tolerance") {
        let (lo, hi) = TOLERANCE_RANGE;
        let f = "plan.optimize.tolerance";
        let tol = number(f, v, &format!("a relative cost tolerance between {lo:e} and {hi:e}"))?;
        if !(lo..=hi).contains(&tol) {
            return Err(invalid(
                f,
                format!(
                    "must be a relative cost tolerance between {lo:e} and {hi:e}, got {tol:e}; the default is {:e}",
                    spec.ftol
                ),
            ));
        }
        spec.ftol = tol;
    }
    if let Some(v) = table.get("max_evaluations") {
        spec.max_evals = integer("plan.optimize.max_evaluations", v, (1, "1"), MAX_EVALUATIONS, "")? as usize;
    }
    Ok(spec)
}

/// `cost = "accel"` or `cost = { accel = 1.0, swing = 10.0 }`.
fn cost(v: &Value) -> Result<CostWeights> {
    let f = "plan.optimize.cost";
    match v {
        Value::String(name) => {
            CostWeights::named(name).ok_or_else(|| invalid(f, format!("unknown cost \"{name}\"; {COST_HELP}")))
        }
        Value::Table(t) => {
            let mut w = CostWeights::default();
            for (key, value) in t {
                let field = format!("{f}.{key}");
                let slot = match key.as_str() {
                    "accel" => &mut w.accel,
                    "force" => &mut w.force,
                    "swing" => &mut w.swing,
                    "torque" => &mut w.torque,
                    _ => {
                        return Err(invalid(
                            field,
                            format!("unknown cost term; a weight table names {}", COSTS.join(", ")),
                        ))
                    }
                };
                let x = number(&field, value, "a finite, non-negative weight")?;
                if !x.is_finite() || x < 0.0 {
                    return Err(invalid(
                        field,
                        format!("must be a finite, non-negative weight, got {x}"),
                    ));
                }
                *slot = x;
            }
            if w.accel + w.force + w.swing + w.torque == 0.0 {
                return Err(invalid(
                    f,
                    format!("the weight table has no positive weight, so there is nothing to minimise; {COST_HELP}"),
                ));
            }
            Ok(w)
        }
        other => Err(invalid(f, format!("got {}; {COST_HELP}", other.type_str()))),
    }
}

/// A number (TOML float or integer); `what` says what is expected.
fn number(field: &str, v: &Value, what: &str) -> Result<f64> {
    match v {
        Value::Float(x) => Ok(*x),
        Value::Integer(i) => Ok(*i as f64),
        other => Err(invalid(field, format!("must be {what}, got {}", other.type_str()))),
    }
}

/// An integer from `lo.0` (which `lo.1` describes) to `hi`; `why` ends the message (why the
/// range ends where it does), when there is something to say.
fn integer(field: &str, v: &Value, lo: (i64, &str), hi: i64, why: &str) -> Result<i64> {
    let range = format!("an integer from {} to {hi}", lo.1);
    let got = match v {
        Value::Integer(i) if (lo.0..=hi).contains(i) => return Ok(*i),
        Value::Integer(i) => i.to_string(),
        Value::Float(x) => format!("the non-integer {x}"),
        other => other.type_str().to_string(),
    };
    Err(invalid(field, format!("must be {range}, got {got}{why}")))
}
