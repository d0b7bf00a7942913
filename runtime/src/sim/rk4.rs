//! Fixed-step classical RK4: the closed loop's `sim.method = "rk4"`, a step per `sim.dt`.
//!
//! It works on a generic right-hand side `f(t, y, dy) -> Result<()>` that writes dy/dt into
//! `dy`, so the plant, a closed loop with a controller, or a test equation plug in alike. All
//! stage buffers are allocated in the constructor: a step never allocates, which matters when
//! a closed-loop simulation calls the integrator once per control sample.
//!
//! On any error the state `y` holds the last accepted value (a failing step never leaves a
//! half-updated state behind).

use crate::error::{InputError, MapError, Result};
use crate::validate::{check_finite, check_len};

/// Classical fourth-order Runge–Kutta with fixed step.
#[derive(Debug, Clone)]
pub struct Rk4 {
    dim: usize,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    tmp: Vec<f64>,
}

/// A time or a step size must be finite; the error names it.
fn check_time(what: &'static str, t: f64) -> Result<()> {
    Ok(check_finite(what, &[t])?)
}

impl Rk4 {
    /// An RK4 stepper for states of length `dim`.
    pub fn new(dim: usize) -> Self {
        Rk4 {
            dim,
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            tmp: vec![0.0; dim],
        }
    }

    /// State dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// One step of size `h` from (t, y); `y` is overwritten with the state at t + h.
    pub fn step<F>(&mut self, mut f: F, t: f64, y: &mut [f64], h: f64) -> Result<()>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    {
        check_len("RK4 state", self.dim, y.len())?;
        let mut k1 = std::mem::take(&mut self.k1);
        let first = f(t, y, &mut k1);
        self.k1 = k1;
        first?;
        self.finish_step(f, t, y, h)
    }

    /// Like [`Rk4::step`] with the first stage f(t, y) already known (`dy0`), as when the caller
    /// has just evaluated it for logging: saves one of the four evaluations.
    pub fn step_with_first<F>(&mut self, f: F, t: f64, y: &mut [f64], dy0: &[f64], h: f64) -> Result<()>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    {
        check_len("RK4 state", self.dim, y.len())?;
        check_len("RK4 first stage", self.dim, dy0.len())?;
        self.k1.copy_from_slice(dy0);
        self.finish_step(f, t, y, h)
    }

    /// Stages 2..4 and the update, with `k1` set.
    fn finish_step<F>(&mut self, mut f: F, t: f64, y: &mut [f64], h: f64) -> Result<()>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    {
        check_time("RK4 time", t)?;
        check_time("RK4 step size", h)?;
        check_finite("RK4 state", y)?;
        check_finite("RK4 first stage", &self.k1)?;
        let n = self.dim;
        for i in 0..n {
            self.tmp[i] = y[i] + 0.5 * h * self.k1[i];
        }
        f(t + 0.5 * h, &self.tmp, &mut self.k2)?;
        for i in 0..n {
            self.tmp[i] = y[i] + 0.5 * h * self.k2[i];
        }
        f(t + 0.5 * h, &self.tmp, &mut self.k3)?;
        for i in 0..n {
            self.tmp[i] = y[i] + h * self.k3[i];
        }
        f(t + h, &self.tmp, &mut self.k4)?;
        for i in 0..n {
            self.tmp[i] = y[i] + h / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
        if self.tmp.iter().any(|v| !v.is_finite()) {
            return Err(MapError::Overflow { what: "RK4 step" }.into());
        }
        y.copy_from_slice(&self.tmp);
        Ok(())
    }

    /// `steps` equal steps from t0 to t1 (lands on t1 up to rounding of the step sum).
    pub fn integrate<F>(&mut self, mut f: F, t0: f64, y: &mut [f64], t1: f64, steps: usize) -> Result<()>
    where
        F: FnMut(f64, &[f64], &mut [f64]) -> Result<()>,
    {
        if steps == 0 {
            return Err(InputError::InvalidParameter {
                field: "RK4 steps".into(),
                message: "must be at least 1".into(),
            }
            .into());
        }
        check_time("RK4 start time", t0)?;
        check_time("RK4 end time", t1)?;
        let h = (t1 - t0) / steps as f64;
        for s in 0..steps {
            // t from the step index, not by accumulation, so the last stage times are exact.
            let t = t0 + s as f64 * h;
            self.step(&mut f, t, y, h)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn exp_rhs(_t: f64, y: &[f64], dy: &mut [f64]) -> Result<()> {
        dy[0] = y[0];
        Ok(())
    }
    fn osc_rhs(_t: f64, y: &[f64], dy: &mut [f64]) -> Result<()> {
        dy[0] = y[1];
        dy[1] = -y[0];
        Ok(())
    }

    /// Global error of `steps` fixed steps on [0, 1].
    fn rk4_fixed_error(rhs: fn(f64, &[f64], &mut [f64]) -> Result<()>, y0: &[f64], exact: &[f64], steps: usize) -> f64 {
        let mut rk = Rk4::new(y0.len());
        let mut y = y0.to_vec();
        rk.integrate(rhs, 0.0, &mut y, 1.0, steps).unwrap();
        y.iter().zip(exact).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max)
    }

    #[test]
    fn rk4_has_order_four() {
        let e = std::f64::consts::E;
        let (c, s) = (1f64.cos(), 1f64.sin());
        for (rhs, y0, exact) in [
            (exp_rhs as fn(f64, &[f64], &mut [f64]) -> Result<()>, vec![1.0], vec![e]),
            (osc_rhs, vec![1.0, 0.0], vec![c, -s]),
        ] {
            let e1 = rk4_fixed_error(rhs, &y0, &exact, 10);
            let e2 = rk4_fixed_error(rhs, &y0, &exact, 20);
            let e3 = rk4_fixed_error(rhs, &y0, &exact, 40);
            let (p1, p2) = ((e1 / e2).log2(), (e2 / e3).log2());
            assert!((3.7..4.3).contains(&p1) && (3.7..4.3).contains(&p2), "orders {p1} {p2}");
        }
    }

    #[test]
    fn rk4_refuses_bad_arguments() {
        assert!(Rk4::new(1).step(exp_rhs, 0.0, &mut [1.0], f64::NAN).is_err());
        assert!(Rk4::new(1).integrate(exp_rhs, 0.0, &mut [1.0], 1.0, 0).is_err());
        assert!(Rk4::new(1).step(exp_rhs, 0.0, &mut [1.0, 2.0], 0.1).is_err());
        // a right-hand side that fails leaves the state as it was
        let mut y = [1.0];
        let r = Rk4::new(1).step(
            |_, _, _| Err(MapError::Overflow { what: "test" }.into()),
            0.0,
            &mut y,
            0.1,
        );
        assert_eq!(r, Err(MapError::Overflow { what: "test" }.into()));
        assert_eq!(y, [1.0]);
    }
}
