//! The `[robust]` section of a scenario file: the sweep settings of `xynr robust` (and of
//! Python's `Scenario.robust`), read and checked when the scenario is parsed, so that the lean
//! library, Python and every command accept and refuse the same tables. The sweep itself is
//! [`crate::app::robust`] (behind the `cli` feature); [`Spec`] is what it is given.

use crate::error::num;
use crate::error::Result;
use crate::validate::invalid;
use serde::Deserialize;

/// The sweep's settings: defaults, `--quick`, and the scenario's `[robust]` table.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// A trial succeeds when its final CP error is below this (m).
    pub threshold: f64,
    /// Values per range (every criterion).
    pub points: usize,
    /// Factor ranges of each link's mass, centre-of-mass distance and inertia.
    pub mass: [f64; 2],
    pub com: [f64; 2],
    pub inertia: [f64; 2],
    /// Hinge offset from the centre of percussion, as a fraction of the joint spacing.
    pub hinge: [f64; 2],
    /// Noise σ range and repetitions per level.
    pub noise: [f64; 2],
    pub noise_repetitions: usize,
    /// Actuator time constant range (s).
    pub lag: [f64; 2],
    /// Delay range (s).
    pub delay: [f64; 2],
    /// Controller period range (s).
    pub period: [f64; 2],
    /// Push amplitude range (relative to the reference torque) and repetitions per level.
    pub push: [f64; 2],
    pub push_repetitions: usize,
}

impl Spec {
    /// The defaults: 21 values per range, 10 noise and 3 push repetitions; `quick`: 5 values,
    /// 3 noise repetitions, 1 push pattern.
    pub fn defaults(quick: bool) -> Spec {
        Spec {
            threshold: 0.01,
            points: if quick { 5 } else { 21 },
            mass: [0.75, 1.25],
            com: [0.75, 1.25],
            inertia: [0.75, 1.25],
            hinge: [-0.05, 0.05],
            noise: [0.0, 0.002],
            noise_repetitions: if quick { 3 } else { 10 },
            lag: [0.0, 0.05],
            delay: [0.0, 0.04],
            period: [0.001, 0.02],
            push: [0.0, 0.1],
            push_repetitions: if quick { 1 } else { 3 },
        }
    }

    /// The defaults overridden by a scenario's `[robust]` table, `sc.robust.as_ref()` (checked
    /// when the scenario was parsed, so nothing here can fail): `quick` takes `quick_points`,
    /// else `points` up to 5.
    pub fn for_table(table: Option<&RobustTable>, quick: bool) -> Spec {
        let mut s = Spec::defaults(quick);
        let Some(r) = table else { return s };
        if let Some(t) = r.threshold {
            s.threshold = t;
        }
        let points = if quick {
            r.quick_points.or(r.points.map(|p| p.min(5)))
        } else {
            r.points
        };
        if let Some(p) = points {
            s.points = p;
        }
        for (v, dst) in [
            (r.mass, &mut s.mass),
            (r.com, &mut s.com),
            (r.inertia, &mut s.inertia),
            (r.hinge, &mut s.hinge),
            (r.noise, &mut s.noise),
            (r.lag, &mut s.lag),
            (r.delay, &mut s.delay),
            (r.period, &mut s.period),
            (r.push, &mut s.push),
        ] {
            if let Some(range) = v {
                *dst = range;
            }
        }
        if let Some(r) = r.noise_repetitions {
            s.noise_repetitions = r;
        }
        if let Some(r) = r.push_repetitions {
            s.push_repetitions = r;
        }
        s
    }

    /// The `points` values of a range, evenly spaced, ends included.
    pub fn values(&self, [lo, hi]: [f64; 2]) -> Vec<f64> {
        let m = self.points;
        if m == 1 || lo == hi {
            return vec![lo];
        }
        (0..m)
            .map(|k| {
                if k + 1 == m {
                    hi
                } else {
                    lo + (hi - lo) * (k as f64 / (m - 1) as f64)
                }
            })
            .collect()
    }
}

/// `[robust]` as written and checked: the settings the file overrides (each `None` keeps the
/// default of [`Spec::defaults`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustTable {
    threshold: Option<f64>,
    points: Option<usize>,
    quick_points: Option<usize>,
    mass: Option<[f64; 2]>,
    com: Option<[f64; 2]>,
    inertia: Option<[f64; 2]>,
    hinge: Option<[f64; 2]>,
    noise: Option<[f64; 2]>,
    noise_repetitions: Option<usize>,
    lag: Option<[f64; 2]>,
    delay: Option<[f64; 2]>,
    period: Option<[f64; 2]>,
    push: Option<[f64; 2]>,
    push_repetitions: Option<usize>,
}

/// Most values per range (`points`, `quick_points`).
const MAX_POINTS: usize = 1001;

/// Most repetitions per value (`noise_repetitions`, `push_repetitions`).
const MAX_REPETITIONS: usize = 1000;

/// Largest |end| of the `noise` (σ in m, rad, m/s, rad/s) and `push` (times the reference
/// torque) ranges. Why 1e3: a σ of 1e3 rad spins a measured angle over hundreds of turns and
/// pushes 50 times the gravity torque already throw the chain over, so every trial fails far
/// below it and the score is already 0 there; far above it the closed loop's products of the
/// state overflow (σ or a push of 1e300 made the LRAP accelerations NaN at t = 0).
const MAX_PERTURBATION: f64 = 1e3;

/// Largest end of the `lag`, `delay` and `period` ranges (s). Why 1e3 s: the scenarios' plans
/// last seconds to minutes, so a lag, a delay or a sampling period of 1e3 s is already longer
/// than the whole run and every trial fails there; a period of 1e300 s evaluated the plan's
/// polynomials at 1e300 s and passed an infinite CP to the flat map.
const MAX_TIME: f64 = 1e3;

/// Parses `[robust]` (the table as written); errors name `robust.<key>` and the valid range.
pub(crate) fn parse(table: &toml::Table) -> Result<RobustTable> {
    let raw: RobustTable = toml::Value::Table(table.clone()).try_into().map_err(|e: toml::de::Error| {
        invalid(
            "robust",
            format!("{}; the keys are threshold, points, quick_points, mass, com, inertia, hinge, noise, noise_repetitions, lag, delay, period, push, push_repetitions", e.message().trim()),
        )
    })?;
    let field = |name: &str| format!("robust.{name}");
    if let Some(t) = raw.threshold {
        if !(t.is_finite() && t > 0.0) {
            return Err(invalid(
                field("threshold"),
                format!("must be a positive distance in m (default 0.01), got {t}"),
            ));
        }
    }
    for (name, v) in [("points", raw.points), ("quick_points", raw.quick_points)] {
        if let Some(p) = v {
            if p == 0 || p > MAX_POINTS {
                return Err(invalid(
                    field(name),
                    format!("must be 1..={MAX_POINTS} values per range, got {p}"),
                ));
            }
        }
    }
    for (name, v, min) in [
        ("mass", raw.mass, 1e-9),
        ("com", raw.com, 1e-9),
        ("inertia", raw.inertia, 1e-9),
        ("hinge", raw.hinge, -0.9),
        ("noise", raw.noise, 0.0),
        ("lag", raw.lag, 0.0),
        ("delay", raw.delay, 0.0),
        ("period", raw.period, 0.0),
        ("push", raw.push, f64::NEG_INFINITY),
    ] {
        if let Some([lo, hi]) = v {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                return Err(invalid(
                    field(name),
                    format!("needs [low, high] with finite low <= high, got [{lo}, {hi}]"),
                ));
            }
            if lo < min {
                return Err(invalid(field(name), format!("the low end must be at least {min} (a factor must stay positive, a hinge offset above -0.9 of the spacing, a time or σ non-negative), got {lo}")));
            }
            let (max, unit) = match name {
                "noise" => (MAX_PERTURBATION, "a σ in m, rad, m/s, rad/s"),
                "push" => (MAX_PERTURBATION, "times the reference torque"),
                "lag" | "delay" | "period" => (MAX_TIME, "s, beyond any plan's duration here"),
                _ => continue,
            };
            if lo.abs().max(hi.abs()) > max {
                return Err(invalid(
                    field(name),
                    format!(
                        "each end must lie within ±{max:e} ({unit}; every trial fails far below that, and beyond it the closed loop's state overflows), got [{}, {}]; sweep up to at most {max:e}",
                        num(lo),
                        num(hi)
                    ),
                ));
            }
        }
    }
    for (name, v) in [
        ("noise_repetitions", raw.noise_repetitions),
        ("push_repetitions", raw.push_repetitions),
    ] {
        if let Some(r) = v {
            if r == 0 || r > MAX_REPETITIONS {
                return Err(invalid(
                    field(name),
                    format!("must be 1..={MAX_REPETITIONS} repetitions, got {r}"),
                ));
            }
        }
    }
    Ok(raw)
}
