//! A planned CP_n trajectory as firmware holds it ([`PlanJet`]): the Bernstein coefficients of
//! every derivative order, computed by the planner (`runtime::plan::planner::Plan`, in
//! double-double) and exported by `xynr export`, and their evaluation into the CP_n jet at t.
//!
//! Hand-written once, not emitted per n: the evaluation is the same for every n, and the degree
//! is a run-time number (4n + 3, plus one per via-point condition). `codegen`'s C twin
//! (`xynr_plan.c`, in `codegen/src/emit_tracker.rs`) runs the same operations in the same order,
//! so the two give the same bits.

/// One plan: duration T, CP_n at t = 0, and per axis the Bernstein coefficients (in λ = t/T,
/// degree `degree − k`) of d^k/dt^k (CP_n − origin) for k = 0..`orders`, each pre-multiplied by
/// the binomial C(degree − k, i): row k of `rows[axis]` starts at k·(degree + 1) and holds
/// degree − k + 1 live values (the rest of the row is padding). Exactly the rows the planner
/// evaluates, so the exported plan's jet is the planner's up to the rounding of the evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanJet<'a> {
    /// T (s); the jet is clamped to [0, T].
    pub duration: f64,
    /// CP_n at t = 0 (m).
    pub origin: [f64; 2],
    /// Polynomial degree in λ.
    pub degree: usize,
    /// Derivative orders held: 2n + 3 for the tracker (orders 0..=2n+2).
    pub orders: usize,
    /// The coefficient rows, x then y, `orders · (degree + 1)` values each.
    pub rows: [&'a [f64]; 2],
}

/// What is wrong with a [`PlanJet`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PlanJetError {
    /// `duration` is not a positive finite number.
    Duration,
    /// `orders` is 0 or exceeds `degree + 1`.
    Orders,
    /// A row array is shorter than `orders · (degree + 1)`.
    RowsLength,
    /// `origin` or a coefficient is not finite.
    NonFinite,
}

impl PlanJet<'_> {
    /// Checks the plan's numbers and lengths (what [`PlanJet::jet`] relies on).
    pub fn validate(&self) -> Result<(), PlanJetError> {
        if !(self.duration.is_finite() && self.duration > 0.0) {
            return Err(PlanJetError::Duration);
        }
        if self.orders == 0 || self.orders > self.degree + 1 {
            return Err(PlanJetError::Orders);
        }
        let len = self.orders * (self.degree + 1);
        if self.rows.iter().any(|r| r.len() < len) {
            return Err(PlanJetError::RowsLength);
        }
        let finite = self.origin.iter().all(|v| v.is_finite())
            && self.rows.iter().all(|r| r[..len].iter().all(|v| v.is_finite()));
        if !finite {
            return Err(PlanJetError::NonFinite);
        }
        Ok(())
    }

    /// The CP_n derivatives of orders 0..`orders` at time t (clamped to [0, T]; NaN counts as 0)
    /// into `cx`, `cy` (each at least `orders` long; a valid plan, see [`PlanJet::validate`]).
    ///
    /// The Volk–Schumaker form: p(λ) = Σ c_i λ^i (1 − λ)^(m − i) by Horner in the ratio
    /// λ/(1 − λ) for λ ≤ 1/2 and (1 − λ)/λ above (never above 1, so as well conditioned as de
    /// Casteljau at O(m)), times the m-th power of the larger weight, built by repeated
    /// multiplication (no `powi`, whose rounding is the compiler's choice) and shared by all
    /// orders from the highest down.
    /// Writes nothing when the lengths do not fit (`orders` above `degree + 1`, short rows or
    /// outputs), so that it never panics.
    pub fn jet(&self, t: f64, cx: &mut [f64], cy: &mut [f64]) {
        let d = self.degree;
        let orders = self.orders;
        let need = orders.saturating_mul(d.saturating_add(1));
        if orders == 0
            || orders > d.saturating_add(1)
            || cx.len() < orders
            || cy.len() < orders
            || self.rows.iter().any(|r| r.len() < need)
        {
            return;
        }
        let mut lam = t / self.duration;
        // NaN takes the first branch
        if lam.is_nan() || lam <= 0.0 {
            lam = 0.0;
        }
        if lam > 1.0 {
            lam = 1.0;
        }
        let upper = lam > 0.5;
        let (w, ratio) = if upper {
            (lam, (1.0 - lam) / lam)
        } else {
            (1.0 - lam, lam / (1.0 - lam))
        };
        let stride = d + 1;
        for (axis, out) in [cx, cy].into_iter().enumerate() {
            let rows = self.rows[axis];
            // w^(d − (orders − 1)) for the highest order, one multiplication per lower order
            let mut pw = 1.0;
            for _ in 0..d + 1 - orders {
                pw *= w;
            }
            for k in (0..orders).rev() {
                let m = d - k;
                let row = &rows[k * stride..k * stride + m + 1];
                let mut acc;
                if upper {
                    acc = row[0];
                    for &c in &row[1..] {
                        acc = acc * ratio + c;
                    }
                } else {
                    acc = row[m];
                    for &c in row[..m].iter().rev() {
                        acc = acc * ratio + c;
                    }
                }
                out[k] = acc * pw;
                pw *= w;
            }
            out[0] += self.origin[axis];
        }
    }
}
