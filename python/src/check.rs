//! `Scenario.check()`'s result: the plan's feasibility, its margins (LRAP accelerations, link
//! angles, each `[plan.limits]` bound's use) and the closed loop's rounding floor, as attributes.

use crate::errors::to_py;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use runtime::app::Scenario;
use runtime::XynrError as E;
use runtime::{MapError, PlanError};

/// What `xynr check` reports, as data.
#[pyclass(module = "xynr", get_all, frozen)]
pub struct Check {
    /// True when the plan exists, passes no singularity and meets every `[plan.limits]` bound.
    feasible: bool,
    /// Why the plan is infeasible (the runtime's message naming the link, time and fix), or None.
    reason: Option<String>,
    /// The plan's duration T (s): the file's, or the shortest one when duration = "shortest"
    /// (None when that search failed).
    duration: Option<f64>,
    /// The plan polynomial's degree in t/T (None when infeasible).
    degree: Option<usize>,
    /// Per link: (min over the plan of |zeta_i^(0)|, the time it occurs).
    min_lrap: Vec<(f64, f64)>,
    /// Per adjacent pair: (min over the plan of |cos(theta_i - theta_{i+1})|, its time).
    min_cos: Vec<(f64, f64)>,
    /// Samples the feasibility check evaluated before refining.
    samples: usize,
    /// Peak use of each `[plan.limits]` bound: dicts with limit, quantity, bound, lower, usage
    /// (the fraction of the bound used), value and time.
    limits: Vec<Py<PyDict>>,
    /// When duration = "shortest": dict with duration, infeasible_below, reason_below, plans_checked.
    shortest: Option<Py<PyDict>>,
    /// The largest CP deviation (m) one ulp of one state component causes in the exact closed
    /// loop with the scenario's poles: dict with deviation, component, time; None when it could
    /// not be computed (see rounding_floor_error).
    rounding_floor: Option<Py<PyDict>>,
    rounding_floor_error: Option<String>,
    /// The poles the closed loop runs with: the file's, or those track.poles = "auto" chose for
    /// the plan (None when infeasible).
    poles: Option<Vec<f64>>,
    /// The adaptive method's CP tolerance (m) the run uses, sim.cp_tol = "auto" chosen; 0 when
    /// off, None under method = "rk4" or when infeasible.
    cp_tol: Option<f64>,
    /// What "auto" chose for track.poles and sim.cp_tol and why, one line each.
    auto: Vec<String>,
}

#[pymethods]
impl Check {
    fn __repr__(&self) -> String {
        match &self.reason {
            None => format!(
                "Check(feasible=True, duration={:?}, min_lrap={:?}, min_cos={:?})",
                self.duration, self.min_lrap, self.min_cos
            ),
            Some(r) => format!("Check(feasible=False, reason={r:?})"),
        }
    }
}

/// Checks the scenario's plan like `xynr check`, without printing. Runs with the GIL released
/// and builds the Python objects afterwards.
pub fn check(py: Python<'_>, sc: &Scenario) -> PyResult<Check> {
    let found = py.detach(|| {
        crate::errors::guard(|| match runtime::app::resolve(sc) {
            Ok(r) => {
                let floor = runtime::sim::ulp_amplification(&sc.robot, &r.plan, &r.tracking.poles);
                Ok(Ok((r, floor)))
            }
            // the plan's own failures are the answer; anything else is bad input
            Err(
                e @ (E::Plan(
                    PlanError::PlanSingular { .. } | PlanError::LimitViolated { .. } | PlanError::RangeViolated { .. },
                )
                | E::Map(MapError::LrapSingular { .. } | MapError::OrthogonalLinks { .. })),
            ) => Ok(Err(e.to_string())),
            Err(e) => Err(to_py(e)),
        })
    })?;
    let mut c = Check {
        feasible: false,
        reason: None,
        duration: match sc.duration {
            runtime::app::PlanDuration::Seconds(s) => Some(s),
            _ => None,
        },
        degree: None,
        min_lrap: vec![],
        min_cos: vec![],
        samples: 0,
        limits: vec![],
        shortest: None,
        rounding_floor: None,
        rounding_floor_error: None,
        poles: None,
        cp_tol: None,
        auto: vec![],
    };
    match found {
        Err(reason) => c.reason = Some(reason),
        Ok((r, floor)) => {
            c.feasible = true;
            c.duration = Some(r.duration());
            c.degree = Some(r.plan.degree());
            c.poles = Some(r.tracking.poles.clone());
            c.cp_tol = match r.tracking.method {
                runtime::sim::Method::Adaptive { cp_tol, .. } => Some(cp_tol),
                runtime::sim::Method::Rk4 => None,
            };
            c.auto = r.tracking.auto.clone();
            if let Some(s) = &r.shortest {
                let d = PyDict::new(py);
                d.set_item("duration", s.duration)?;
                d.set_item("infeasible_below", s.infeasible_below)?;
                d.set_item("reason_below", &s.reason_below)?;
                d.set_item("plans_checked", s.plans_checked)?;
                c.shortest = Some(d.unbind());
            }
            c.min_lrap = r.feasibility.min_lrap;
            c.min_cos = r.feasibility.min_cos;
            c.samples = r.feasibility.samples;
            for u in r.usage {
                let d = PyDict::new(py);
                d.set_item("limit", u.channel.limit())?;
                d.set_item("quantity", u.channel.quantity.to_string())?;
                d.set_item("bound", u.channel.bound)?;
                d.set_item("lower", u.channel.lower())?;
                d.set_item("usage", u.usage)?;
                d.set_item("value", u.value)?;
                d.set_item("time", u.time)?;
                c.limits.push(d.unbind());
            }
            match floor {
                Ok(a) => {
                    let d = PyDict::new(py);
                    d.set_item("deviation", a.deviation)?;
                    d.set_item("component", &a.component)?;
                    d.set_item("time", a.time)?;
                    c.rounding_floor = Some(d.unbind());
                }
                Err(e) => c.rounding_floor_error = Some(e.to_string()),
            }
        }
    }
    Ok(c)
}
