//! The time-optimal plan as one nonlinear program: the duration is a decision variable beside
//! the free coefficients, and SLSQP minimises it under every `[plan.limits]` bound at constraint
//! points fixed in λ = t/T, with exact gradients (a rest-to-rest member of the family keeps its
//! shape in λ, so its jet of order k scales by T^-k); the result is then certified by the same
//! continuous limit check as every optimised plan, with refinement rounds where it fails.
//!
//! This replaces a bisection over T that ran a whole cost-optimal solve at every trial duration,
//! where the solves below T* could not tell an infeasible family from a hard start.

use crate::error::Result;
use crate::model::base::Base;
use crate::plan::family::{Family, Measure, NodeJets};
use crate::plan::limits::{LimitCheck, Usage};
use crate::plan::optimize::{
    bounds, each_bound, preconditioner, quadrature_for, singularity_guard, verify, widen_zone, zone_bounds, Attempt,
    Bound, CostWeights, Discretised, Eval, Optimized, OptimizedShortest, Optimizer, Problem, Rejected, SolveOutcome,
    MAX_EXTRA,
};
use crate::plan::planner::Plan;
use crate::plan::quadrature::{Quadrature, POINTS, SUBINTERVALS};
use crate::Generic;
use nalgebra::DMatrix;
use num_dual::Dual64;
use std::time::Instant;

/// Refinement rounds of the time-optimal program at most (each adds the time where the
/// continuous check found a limit exceeded between constraint points).
const ROUNDS: usize = 24;

/// The smallest duration scale s = T / T0 the program may reach: below it the limits do not
/// bind and the bisection's error says so.
const S_MIN: f64 = 0.02;

/// The duration reported as failing is T* (1 − BELOW): the program's solution is a local minimum
/// of T, so no member near it meets the sampled limits at any shorter duration.
const BELOW: f64 = 1e-4;

/// How far above zero a sampled constraint of the program may end (of its squared bound; the
/// points keep [`MARGIN`](crate::plan::optimize) of it free, and the continuous check judges the plan).
const FEASIBLE: f64 = 1e-9;

/// The program in x = (c, s), T = s T0: minimise s subject to every bound at every constraint
/// point, whose jets are taken at λ_j T0.
struct TimeProblem {
    nodes: Vec<NodeJets>,
    bounds: Vec<Bound>,
    measure: Measure,
    base: Base,
    /// The scan's points: [`SCAN`] + 1 even times over [0, 1] in λ, their jets at T0.
    scan: Vec<NodeJets>,
    /// Which scan points are already constraint points.
    taken: Vec<bool>,
}

/// Intervals of the scan between solves.
const SCAN: usize = 1024;

impl TimeProblem {
    /// Every bound's value at the constraint point `node` for x = (c, s), without gradients.
    fn values(&mut self, node: &NodeJets, x: &[f64], out: &mut Vec<f64>) -> Result<()> {
        let dim = x.len() - 1;
        let mut zeta = vec![Dual64::from(0.0); self.measure.n()];
        let q = self.measure.along_scaled(node, &x[..dim], x[dim], 0, &mut zeta)?;
        let joint_base = Some(self.base).filter(|_| self.bounds.iter().any(Bound::is_joint));
        out.clear();
        out.resize(self.bounds.len(), 0.0);
        let g0 = self.measure.g0();
        each_bound(
            &self.bounds,
            (&q, &zeta, &self.measure),
            joint_base.as_ref().into(),
            g0,
            |bi, v| out[bi] = v.re,
        )
    }

    /// Adds as constraint points the scan points where a bound exceeds its sampled level at a
    /// local maximum of its value along the scan; how many were added.
    fn add_peaks(&mut self, x: &[f64]) -> Result<usize> {
        let nb = self.bounds.len();
        let scan = std::mem::take(&mut self.scan);
        let mut g = Vec::with_capacity(scan.len() * nb);
        let mut one = Vec::new();
        for node in &scan {
            self.values(node, x, &mut one)?;
            g.extend_from_slice(&one);
        }
        let mut added = 0;
        for i in 0..scan.len() {
            let peak = (0..nb).any(|b| {
                let v = g[i * nb + b];
                let left = if i > 0 { g[(i - 1) * nb + b] } else { f64::NEG_INFINITY };
                let right = g.get((i + 1) * nb + b).copied().unwrap_or(f64::NEG_INFINITY);
                v > FEASIBLE && v >= left && v >= right
            });
            if peak && !self.taken[i] {
                self.taken[i] = true;
                self.nodes.push(scan[i].clone());
                added += 1;
            }
        }
        self.scan = scan;
        Ok(added)
    }
}

impl Discretised for TimeProblem {
    fn m(&self) -> usize {
        self.nodes.len() * self.bounds.len()
    }

    fn eval(&mut self, x: &[f64]) -> Eval {
        let dim = x.len() - 1;
        let (c, s) = (&x[..dim], x[dim]);
        let m = self.m();
        let mut e = Eval {
            x: x.to_vec(),
            cost: s,
            grad: vec![0.0; dim + 1],
            cons: vec![0.0; m],
            cons_grad: vec![vec![0.0; dim + 1]; m],
            ok: true,
            error: None,
        };
        e.grad[dim] = 1.0;
        let g0 = self.measure.g0();
        let mut zeta = vec![Dual64::from(0.0); self.measure.n()];
        let joint_base = Some(self.base).filter(|_| self.bounds.iter().any(Bound::is_joint));
        for (ni, node) in self.nodes.iter().enumerate() {
            for dir in 0..=dim {
                let q = match self.measure.along_scaled(node, c, s, dir, &mut zeta) {
                    Ok(q) => q,
                    Err(err) => {
                        e.ok = false;
                        e.error = Some(err);
                        return e;
                    }
                };
                if !e.bounds_at(
                    &self.bounds,
                    (&q, &zeta, &self.measure),
                    joint_base.as_ref().into(),
                    g0,
                    (ni, dir),
                ) {
                    return e;
                }
            }
        }
        e
    }

    fn feasibility_tolerance(&self) -> Option<f64> {
        Some(FEASIBLE)
    }
}

/// Whether the minimal plans from `start` to `goal` keep their shape in λ = t/T: their control
/// points over T0 and over 2 T0 agree (rest-to-rest, no vias), so the program's scaled jets are
/// the plans' own. To 1e-12 of the largest: the solve for the control points rounds by about
/// 1e-13 of them at T0 = 30 s, while a shape that does change with T differs at order one.
fn scale_free(a: &Plan, b: &Plan) -> bool {
    (0..2).all(|axis| {
        let (p, q) = (a.control_points(axis), b.control_points(axis));
        let size = p.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        p.len() == q.len() && p.iter().zip(q).all(|(u, v)| (u - v).abs() <= 1e-12 * size)
    })
}

/// The minimal plan over `duration`, its family and the member with free coefficients `c`.
fn member(
    maps: &mut Generic,
    (start, goal): (&[f64], &[f64]),
    duration: f64,
    extra: usize,
    c: &[f64],
) -> Result<(Plan, Family, Plan)> {
    let minimal = Plan::new(maps, start, goal, duration)?;
    let family = Family::new(&minimal, extra)?;
    let plan = family.plan(c)?;
    Ok((minimal, family, plan))
}

impl Optimizer<'_> {
    /// The time-optimal plan by the program of this module, started from the minimal plan over
    /// `search_from`, or `None` when the program does not apply (via points, boundary states in
    /// motion, an `extra` out of range) or does not reach a certified plan; the bisection of
    /// [`Optimizer::shortest`] then runs as before.
    pub(super) fn time_optimal(
        &mut self,
        maps: &mut Generic,
        start: &[f64],
        goal: &[f64],
        search_from: f64,
    ) -> Result<Option<(Optimized, OptimizedShortest)>> {
        let clock = Instant::now();
        let spec = *self.spec;
        if spec.extra == 0 || spec.extra > MAX_EXTRA {
            return Ok(None);
        }
        let t0 = search_from;
        let (Ok(minimal0), Ok(twice)) = (Plan::new(maps, start, goal, t0), Plan::new(maps, start, goal, 2.0 * t0))
        else {
            return Ok(None);
        };
        if !scale_free(&minimal0, &twice) {
            return Ok(None);
        }
        if self.limits.zeta_margin.is_none() && minimal0.check_feasible(maps).is_err() {
            return Ok(None);
        }
        let family0 = Family::new(&minimal0, spec.extra)?;
        let dim = family0.dim();
        let zero = vec![0.0; dim];
        // the constraint points: the default cost rule's nodes over [0, 1], in λ
        let unit = Quadrature::new(1.0, SUBINTERVALS, POINTS);
        let nodes: Vec<NodeJets> = unit.nodes.iter().map(|&l| family0.jets_at(l * t0)).collect();
        let mut measure = self.measure(minimal0.sigma());
        let mut bounds = bounds(self.limits, self.robot.n());
        if self.limits.zeta_margin.is_none() {
            bounds.extend(singularity_guard(&mut measure, &nodes, dim)?);
        }
        bounds.extend(zone_bounds(self.zones));
        let (t, quad, weights, top) = self.scaling(&family0, &measure, t0)?;
        let scan: Vec<NodeJets> = (0..=SCAN)
            .map(|i| family0.jets_at(i as f64 / SCAN as f64 * t0))
            .collect();
        let mut problem = TimeProblem {
            nodes,
            bounds,
            measure,
            base: *self.base,
            taken: vec![false; scan.len()],
            scan,
        };
        let mut attempt = Attempt {
            minimal: &minimal0,
            family: family0.clone(),
            quad,
            weights,
            top,
            duration: Some(t0),
            start: clock,
            minimal_cost: 0.0,
            evaluations: 0,
        };
        let mut check = LimitCheck::new(self.robot, self.base, self.limits)?;
        let mut x: Vec<f64> = zero.iter().copied().chain([1.0]).collect();
        for round in 1..=ROUNDS {
            let left = spec.max_evals.saturating_sub(attempt.evaluations);
            if left == 0 {
                return Ok(None);
            }
            let solved = self.solve(
                &mut problem,
                &t,
                &x,
                &attempt,
                (attempt.evaluations, left),
                Some((S_MIN, 10.0)),
            );
            attempt.evaluations += solved.evaluations;
            x = solved.x.clone();
            let e = problem.eval(&x);
            let worst = e.cons.iter().fold(f64::NEG_INFINITY, |m, &v| m.max(v));
            let s = x[dim];
            if !e.ok || worst > 1e-6 || !(s > S_MIN * 1.01) {
                return Ok(None);
            }
            // the scan's peaks above the bounds become constraint points before any plan is built
            match problem.add_peaks(&x) {
                Ok(0) => {}
                Ok(_) => continue,
                Err(_) => return Ok(None),
            }
            let duration = s * t0;
            let Ok((minimal, family, plan)) = member(maps, (start, goal), duration, spec.extra, &x[..dim]) else {
                return Ok(None);
            };
            match verify(&plan, maps, &mut check, self.zones) {
                Ok(usage) => {
                    let evaluations = attempt.evaluations;
                    return self
                        .certified(
                            (&minimal, family, plan),
                            x,
                            (round, evaluations),
                            (solved, usage),
                            &problem,
                            clock,
                        )
                        .map(Some);
                }
                Err(rejected) if rejected.time.is_finite() => {
                    let Rejected { time, zone, .. } = *rejected;
                    // the same λ on the program's jets at T0; a zone entered between the points
                    // again widens its margin, as a limit's does
                    widen_zone(&mut problem.bounds, zone);
                    problem.nodes.push(family0.jets_at(time / duration * t0));
                }
                Err(_) => return Ok(None),
            }
        }
        Ok(None)
    }

    /// The program's variable scaling, as in the cost solves: c = L⁻ᵀ z for the cost's
    /// Gauss–Newton matrix at the minimal plan, and s as it is (about 1); with the cost's
    /// quadrature and normalised weights, which the attempt reports against.
    fn scaling(
        &self,
        family0: &Family,
        measure: &Measure,
        t0: f64,
    ) -> Result<(DMatrix<f64>, Quadrature, CostWeights, f64)> {
        let dim = family0.dim();
        let zero = vec![0.0; dim];
        let (weights, top) = self.spec.cost.normalised();
        let quad = Quadrature::default_for(t0);
        let mut cost = Problem {
            weights,
            quad_weights: quad.weights.clone(),
            nodes: quad.nodes.iter().map(|&t| family0.jets_at(t)).collect(),
            bounds: Vec::new(),
            measure: measure.clone(),
            base: Some(*self.base),
            scale: 1.0,
            serial: None,
        };
        let unit_cost = cost.cost(&zero)?;
        cost.scale = if unit_cost > 0.0 { 1.0 / unit_cost } else { 1.0 };
        let tc = preconditioner(&mut cost, &zero)?;
        let mut t = DMatrix::<f64>::identity(dim + 1, dim + 1);
        t.view_mut((0, 0), (dim, dim)).copy_from(&tc);
        Ok((t, quad, weights, top))
    }

    /// What a program's last solve that stopped short of its tolerance reached (its objective is
    /// the duration: at T* the limits fix the plan, and its cost is only reported).
    fn program_warning(&self, status: &str) -> Option<String> {
        (!matches!(status, "FtolReached" | "XtolReached")).then(|| {
            format!(
                "the time-optimal program's last solve (objective T, relative tolerance {:e}) ended with {status}; T* is the shortest duration it reached with every sampled limit met, and its plan passed the continuous check",
                self.spec.ftol
            )
        })
    }

    /// The optimised plan and the search's summary from the program's certified solution `x` at
    /// the duration of `minimal`, after `rounds` rounds.
    fn certified(
        &mut self,
        (minimal, family, plan): (&Plan, Family, Plan),
        x: Vec<f64>,
        (rounds, evaluations): (usize, usize),
        (solved, usage): (SolveOutcome, Vec<Usage>),
        program: &TimeProblem,
        clock: Instant,
    ) -> Result<(Optimized, OptimizedShortest)> {
        let duration = minimal.duration();
        let dim = x.len() - 1;
        let (weights, top) = self.spec.cost.normalised();
        let (quad, _) = quadrature_for(&mut self.measure(minimal.sigma()), &family, weights, &vec![0.0; dim])?;
        let mut attempt = Attempt {
            minimal,
            quad,
            family,
            weights,
            top,
            duration: Some(duration),
            start: clock,
            minimal_cost: 0.0,
            evaluations: 0,
        };
        let (mut problem, _) = self.problem(&mut attempt)?;
        attempt.evaluations = evaluations;
        let mut o = self.finish(
            &mut problem,
            attempt,
            plan,
            x[..dim].to_vec(),
            rounds,
            (solved.status.clone(), self.program_warning(&solved.status)),
            usage,
        )?;
        o.stats.constraint_points = program.nodes.len();
        let search = OptimizedShortest {
            duration,
            infeasible_below: duration * (1.0 - BELOW),
            reason_below: format!(
                "below T* no member of the family near the time-optimal program's solution meets the sampled limits (T* is the program's local minimum of T, SLSQP {})",
                solved.status
            ),
            tried: rounds,
            time: clock.elapsed(),
            program: true,
        };
        Ok((o, search))
    }
}
