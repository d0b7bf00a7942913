//! The generic implementation for any n: flat map, reverse map and controller over jets.
//!
//! This is the reference the generated code is checked against and the baseline it is
//! benchmarked against, so it is written to be fast: every buffer lives in a workspace built
//! once in [`Generic::new`], and no call allocates. The algorithm is `docs/ALGORITHM.md`.

use crate::error::Result;
use crate::error::{InputError, MapError};
use crate::maps::data::{flat_jet_len, state_jet_len, state_len, ControlOutput, FlatOutput};
use crate::maps::jet::{self, Scalar};
use crate::model::robot::Robot;
use crate::model::state::Layout;
use crate::validate::{check_axis_pair, check_input, check_len_for, check_output};

/// |ζ_i^(0)| below this (m/s²) is treated as the dynamic singularity: the link angle is undefined.
/// The emitted modules test the same constant in line.
pub const ZETA_EPS: f64 = generated::ZETA_EPS;
/// |cos(θ_i − θ_{i+1})| below this is treated as the configuration singularity.
pub const COS_EPS: f64 = generated::COS_EPS;

/// Generic maps with their workspace. One per robot; `&mut self` because the workspace is reused.
#[derive(Debug, Clone)]
pub struct Generic {
    n: usize,
    l: Vec<f64>,
    /// (λ_ij − l_j), row-major n x n, used for j > i (Eq. 20).
    dl: Vec<f64>,
    g0: f64,
    /// Jet capacity: orders 0..=2n+2.
    w: usize,
    th: Vec<f64>,
    c: Vec<f64>,
    s: Vec<f64>,
    z: Vec<f64>,
    ax: Vec<f64>,
    ay: Vec<f64>,
    anx: Vec<f64>,
    any: Vec<f64>,
    sq: Vec<f64>,
    zj: Vec<f64>,
    xt: Vec<f64>,
    yt: Vec<f64>,
    tmp: Vec<f64>,
    /// LRAP accelerations computed by the last reverse/controller evaluation.
    lrap: Vec<f64>,
    /// Controller output reused by `f` and `g`, so they allocate nothing per call.
    scratch: ControlOutput,
}

impl Generic {
    /// Builds the maps for a validated robot.
    pub fn new(robot: &Robot) -> Result<Self> {
        let n = robot.n();
        let mut dl = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                dl[i * n + j] = robot.lambda(i, j) - robot.l()[j];
            }
        }
        for i in 0..n.saturating_sub(1) {
            let d = dl[i * n + i + 1];
            if d.abs() <= 1e-12 * robot.l()[i + 1] {
                return Err(InputError::InvalidParameter {
                    field: format!("robot.passive[{}]", i + 1),
                    message: format!(
                        "lambda_{},{} equals l_{} ({}); the LRAP recursion has no pivot, change this link's mass or centre of mass",
                        i + 1,
                        i + 2,
                        i + 2,
                        robot.l()[i + 1]
                    ),
                }.into());
            }
        }
        let w = 2 * n + 3;
        Ok(Generic {
            n,
            l: robot.l().to_vec(),
            dl,
            g0: robot.g0(),
            w,
            th: vec![0.0; n * w],
            c: vec![0.0; n * w],
            s: vec![0.0; n * w],
            z: vec![0.0; w],
            ax: vec![0.0; w],
            ay: vec![0.0; w],
            anx: vec![0.0; w],
            any: vec![0.0; w],
            sq: vec![0.0; w],
            zj: vec![0.0; w],
            xt: vec![0.0; w],
            yt: vec![0.0; w],
            tmp: vec![0.0; w],
            lrap: vec![0.0; n],
            scratch: ControlOutput::new(n),
        })
    }

    /// Number of passive links.
    pub fn n(&self) -> usize {
        self.n
    }

    // ---------------------------------------------------------------- flat map

    /// Flat map (allocating twin of [`Generic::flat_map_into`]), all branch signs +1.
    pub fn flat_map(&mut self, cx: &[f64], cy: &[f64]) -> Result<FlatOutput> {
        let mut out = FlatOutput::new(self.n);
        let sigma = vec![1.0; self.n];
        self.flat_map_into(&sigma, cx, cy, &mut out)?;
        Ok(out)
    }

    /// CP_n jet (orders 0..=2n+2) → state, controller states, LRAP accelerations.
    /// `sigma[i] = ±1` picks the sign of ζ_i^(0) (the branch of θ_i).
    pub fn flat_map_into(&mut self, sigma: &[f64], cx: &[f64], cy: &[f64], out: &mut FlatOutput) -> Result<()> {
        let n = self.n;
        check_input("cx", n, cx, flat_jet_len(n))?;
        check_input("cy", n, cy, flat_jet_len(n))?;
        check_input("sigma", n, sigma, n)?;
        out.check_shape(n)?;
        self.lrap_chain(sigma, cx, cy, 0, &mut out.lrap)?;
        let w = self.w;
        // Angles and their rates from the unit vectors (atan2 recurrence, order 2).
        for i in 0..n {
            let (s, c) = (&self.s[i * w..i * w + 3], &self.c[i * w..i * w + 3]);
            jet::atan2_into(s, c, &mut self.th[i * w..i * w + 3], &mut self.tmp[..3]);
            out.q[Layout::new(n).theta_at(i + 1)] = self.th[i * w];
            out.qd[Layout::new(n).theta_at(i + 1)] = self.th[i * w + 1];
            out.thdd[i] = 2.0 * self.th[i * w + 2];
        }
        // Base point: x0 = CP − Σ l_j e_j and two derivatives.
        let mut b = [[0.0; 2]; 3];
        for (k, bk) in b.iter_mut().enumerate() {
            let mut x = self.xt[k];
            let mut y = self.yt[k];
            for j in 0..n {
                x -= self.l[j] * self.c[j * w + k];
                y -= self.l[j] * self.s[j * w + k];
            }
            *bk = [x, y];
        }
        out.q[0] = b[0][0];
        out.q[1] = b[0][1];
        out.qd[0] = b[1][0];
        out.qd[1] = b[1][1];
        out.base_acc = [2.0 * b[2][0], 2.0 * b[2][1]];
        out.a = [out.base_acc[0], out.base_acc[1] + self.g0];
        let (c1, s1) = (self.c[0], self.s[0]);
        out.frame_acc = [c1 * out.a[0] + s1 * out.a[1], -s1 * out.a[0] + c1 * out.a[1]];
        // Controller states ζ_n^(k), ξ_n^(k) (Eq. 28), e_n at t = 0.
        let (cn, sn) = (self.c[(n - 1) * w], self.s[(n - 1) * w]);
        for k in 0..=2 * n {
            out.zeta[k] = cn * cx[k + 2] + sn * cy[k + 2];
            out.xi[k] = -sn * cx[k + 2] + cn * cy[k + 2];
        }
        out.zeta[0] += sn * self.g0;
        out.xi[0] = 0.0;
        for v in [&out.q, &out.qd, &out.thdd, &out.zeta, &out.xi, &out.lrap] {
            check_output("flat map", v)?;
        }
        check_output("flat map", &out.a)?;
        check_output("flat map", &out.base_acc)?;
        check_output("flat map", &out.frame_acc)?;
        Ok(())
    }

    /// The LRAP vector A_link = P_link'' + g at t = 0 (0-based link) from a CP_n jet (orders
    /// 0..=2n+2). Only the links outside `link` are computed, so the planner can follow one
    /// link's zero without the (then ill-conditioned) links inside it.
    pub fn lrap_vector(&mut self, sigma: &[f64], cx: &[f64], cy: &[f64], link: usize) -> Result<[f64; 2]> {
        let n = self.n;
        check_input("cx", n, cx, flat_jet_len(n))?;
        check_input("cy", n, cy, flat_jet_len(n))?;
        check_input("sigma", n, sigma, n)?;
        if link >= n {
            return Err(InputError::WrongLength {
                what: "link index",
                n: Some(n),
                expected: n,
                got: link + 1,
            }
            .into());
        }
        let mut lrap = std::mem::take(&mut self.lrap);
        let res = self.lrap_chain(sigma, cx, cy, link + 1, &mut lrap);
        self.lrap = lrap;
        res?;
        let (mut x, mut y) = (self.anx[0], self.any[0]);
        for j in link + 1..n {
            let d = 2.0 * self.dl[link * n + j];
            x += d * self.c[j * self.w + 2];
            y += d * self.s[j * self.w + 2];
        }
        check_output("LRAP vector", &[x, y])?;
        Ok([x, y])
    }

    /// Jets of e_i for links `lowest..n` (Eq. 20 recursion); A_lowest stays in ax/ay; sets
    /// `lrap[i]` = ζ_i^(0). Fails on the first link whose |A_i| vanishes.
    fn lrap_chain(&mut self, sigma: &[f64], cx: &[f64], cy: &[f64], lowest: usize, lrap: &mut [f64]) -> Result<()> {
        let chain = Chain {
            n: self.n,
            w: self.w,
            dl: &self.dl,
            g0: self.g0,
        };
        let scratch = ChainScratch {
            xt: &mut self.xt,
            yt: &mut self.yt,
            anx: &mut self.anx,
            any: &mut self.any,
            ax: &mut self.ax,
            ay: &mut self.ay,
            sq: &mut self.sq,
            zj: &mut self.zj,
            c: &mut self.c,
            s: &mut self.s,
        };
        chain.run(sigma, cx, cy, lowest, lrap, scratch)
    }

    // ------------------------------------------------------- Taylor-mode engine

    /// Sets θ jets of order 0 and 1 from the state and z_0, checking both singularities.
    fn load_state(&mut self, state: &[f64]) -> Result<()> {
        let n = self.n;
        check_input("state", n, state, state_len(n))?;
        let w = self.w;
        for j in 0..n {
            let b = j * w;
            self.th[b] = state[Layout::new(n).theta_at(j + 1)];
            self.th[b + 1] = state[Layout::new(n).theta_dot_at(j + 1)];
            let (s0, c0) = self.th[b].sin_cos();
            self.s[b] = s0;
            self.c[b] = c0;
            let (s1, c1) = jet::sin_cos_coeff(&self.th[b..b + w], &self.s[b..b + w], &self.c[b..b + w], 1);
            self.s[b + 1] = s1;
            self.c[b + 1] = c1;
        }
        for i in 0..n.saturating_sub(1) {
            let cos = self.c[i * w] * self.c[(i + 1) * w] + self.s[i * w] * self.s[(i + 1) * w];
            if !(cos.abs() > COS_EPS) {
                return Err(MapError::OrthogonalLinks { link: i + 1, cos }.into());
            }
        }
        self.z[0] = state[Layout::new(n).zeta_at(0)];
        if !(self.z[0].abs() > ZETA_EPS) {
            return Err(MapError::LrapSingular {
                link: n,
                value: self.z[0],
            }
            .into());
        }
        self.z[1] = self.z_coeff(1, state[Layout::new(n).zeta_at(1)]);
        Ok(())
    }

    /// z_m from ζ_n^(m): z_m = ζ^(m)/m! − Σ_{a<m} z_a (e_{n,0} · e_{n,m−a}).
    fn z_coeff(&self, m: usize, zeta_m: f64) -> f64 {
        let b = (self.n - 1) * self.w;
        let (c0, s0) = (self.c[b], self.s[b]);
        let mut acc = zeta_m / jet::factorial(m);
        for a in 0..m {
            acc -= self.z[a] * (c0 * self.c[b + m - a] + s0 * self.s[b + m - a]);
        }
        acc
    }

    /// [A_i]_k = [z e_n]_k + Σ_{j>i} (λ_ij − l_j)(k+1)(k+2) e_{j,k+2}.
    fn a_coeff(&self, i: usize, k: usize) -> (f64, f64) {
        let (n, w) = (self.n, self.w);
        let b = (n - 1) * w;
        let (mut x, mut y) = (0.0, 0.0);
        for q in 0..=k {
            x += self.z[q] * self.c[b + k - q];
            y += self.z[q] * self.s[b + k - q];
        }
        let f = ((k + 1) * (k + 2)) as f64;
        for j in i + 1..n {
            let d = self.dl[i * n + j] * f;
            x += d * self.c[j * w + k + 2];
            y += d * self.s[j * w + k + 2];
        }
        (x, y)
    }

    /// θ_{j,p} from constraint j−1 (e_{j−1}^⊥ · A_{j−1} = 0) at Taylor order p − 2.
    fn solve_theta(&mut self, j: usize, p: usize) {
        let (n, w) = (self.n, self.w);
        let bj = j * w;
        self.th[bj + p] = 0.0;
        let (sp, cp) = jet::sin_cos_coeff(&self.th[bj..bj + w], &self.s[bj..bj + w], &self.c[bj..bj + w], p);
        self.s[bj + p] = sp;
        self.c[bj + p] = cp;
        let i = j - 1;
        let bi = i * w;
        let m = p - 2;
        let mut r = 0.0;
        for a in 0..=m {
            let (x, y) = self.a_coeff(i, m - a);
            r += -self.s[bi + a] * x + self.c[bi + a] * y;
        }
        let cos = self.c[bi] * self.c[bj] + self.s[bi] * self.s[bj];
        let coef = self.dl[i * n + j] * ((m + 1) * (m + 2)) as f64 * cos;
        let t = -r / coef;
        self.th[bj + p] = t;
        self.s[bj + p] += t * self.c[bj];
        self.c[bj + p] -= t * self.s[bj];
    }

    /// Runs the order-by-order schedule. Link j gets θ to order 2j+1 (+1 when `extra`); with
    /// `extra`, θ_{1,2} is a free parameter set to 0 (the controller fixes it afterwards).
    fn taylor_schedule(&mut self, state: &[f64], extra: bool) {
        let n = self.n;
        let w = self.w;
        let top = |j: usize| 2 * j + 1 + usize::from(extra);
        let pmax = top(n - 1);
        for p in 2..=pmax {
            for j in (1..n).rev() {
                if p <= top(j) {
                    self.solve_theta(j, p);
                }
            }
            if extra && p == 2 {
                self.th[2] = 0.0;
                let (s2, c2) = jet::sin_cos_coeff(&self.th[..w], &self.s[..w], &self.c[..w], 2);
                self.s[2] = s2;
                self.c[2] = c2;
            }
            if p < 2 * n {
                self.z[p] = self.z_coeff(p, state[Layout::new(n).zeta_at(p)]);
            }
        }
        // LRAP accelerations at t = 0: ζ_i^(0) = e_{i,0} · [A_i]_0.
        for i in 0..n - 1 {
            let (x, y) = self.a_coeff(i, 0);
            self.lrap[i] = self.c[i * w] * x + self.s[i * w] * y;
        }
        self.lrap[n - 1] = self.z[0];
    }

    /// e_n^⊥ · CP^[k+2] = k! Σ_a z_a (e^⊥_{n,0} · e_{n,k−a}) for k ≥ 1 (terms with a = k vanish).
    fn xi(&self, k: usize) -> f64 {
        let b = (self.n - 1) * self.w;
        let (c0, s0) = (self.c[b], self.s[b]);
        let mut acc = 0.0;
        for a in 0..k {
            acc += self.z[a] * (-s0 * self.c[b + k - a] + c0 * self.s[b + k - a]);
        }
        acc * jet::factorial(k)
    }

    // ------------------------------------------------------------- reverse map

    /// Reverse map (allocating twin of [`Generic::state_to_flat_into`]).
    pub fn state_to_flat(&mut self, state: &[f64]) -> Result<(Vec<f64>, Vec<f64>)> {
        let len = state_jet_len(self.n);
        let (mut cx, mut cy) = (vec![0.0; len], vec![0.0; len]);
        self.state_to_flat_into(state, &mut cx, &mut cy)?;
        Ok((cx, cy))
    }

    /// Extended state → CP_n derivatives of orders 0..=2n+1 (Eqs. 22, 26, 28).
    pub fn state_to_flat_into(&mut self, state: &[f64], cx: &mut [f64], cy: &mut [f64]) -> Result<()> {
        let n = self.n;
        let len = state_jet_len(n);
        check_axis_pair("cx/cy", n, cx, cy, len)?;
        self.load_state(state)?;
        self.taylor_schedule(state, false);
        self.check_lrap()?;
        let w = self.w;
        let bv = Layout::new(n).base_velocity();
        let (mut x0, mut y0, mut x1, mut y1) = (state[Layout::BASE], state[Layout::BASE + 1], state[bv], state[bv + 1]);
        for j in 0..n {
            x0 += self.l[j] * self.c[j * w];
            y0 += self.l[j] * self.s[j * w];
            x1 += self.l[j] * self.c[j * w + 1];
            y1 += self.l[j] * self.s[j * w + 1];
        }
        cx[0] = x0;
        cy[0] = y0;
        cx[1] = x1;
        cy[1] = y1;
        let b = (n - 1) * w;
        for k in 2..len {
            let m = k - 2;
            let (mut x, mut y) = (0.0, 0.0);
            for q in 0..=m {
                x += self.z[q] * self.c[b + m - q];
                y += self.z[q] * self.s[b + m - q];
            }
            let f = jet::factorial(m);
            cx[k] = x * f;
            cy[k] = y * f;
        }
        cy[2] -= self.g0;
        check_output("reverse map", cx)?;
        check_output("reverse map", cy)?;
        Ok(())
    }

    /// LRAP accelerations ζ_1^(0)..ζ_n^(0) of an extended state (allocating).
    pub fn lrap_of_state(&mut self, state: &[f64]) -> Result<Vec<f64>> {
        let mut out = vec![0.0; self.n];
        self.lrap_of_state_into(state, &mut out)?;
        Ok(out)
    }

    /// [`Generic::lrap_of_state`] into a buffer of length n. Only the order-2 round of the
    /// schedule runs: ζ_i^(0) = e_i · A_i(0) needs θ̈_{i+1..n} and nothing of higher order.
    pub fn lrap_of_state_into(&mut self, state: &[f64], out: &mut [f64]) -> Result<()> {
        if out.len() != self.n {
            return Err(InputError::WrongLength {
                what: "LRAP output",
                n: Some(self.n),
                expected: self.n,
                got: out.len(),
            }
            .into());
        }
        self.load_state(state)?;
        self.order2_round();
        check_output("LRAP accelerations", &self.lrap)?;
        out.copy_from_slice(&self.lrap);
        Ok(())
    }

    /// The order-2 round alone: θ̈_2..θ̈_n from the constraints, θ_{1,2} = 0 (θ̈_1 depends on
    /// ¹ÿ0, which nothing here needs), and the LRAP accelerations at t = 0.
    fn order2_round(&mut self) {
        let n = self.n;
        let w = self.w;
        for j in (1..n).rev() {
            self.solve_theta(j, 2);
        }
        self.th[2] = 0.0;
        let (s2, c2) = jet::sin_cos_coeff(&self.th[..w], &self.s[..w], &self.c[..w], 2);
        self.s[2] = s2;
        self.c[2] = c2;
        for i in 0..n - 1 {
            let (x, y) = self.a_coeff(i, 0);
            self.lrap[i] = self.c[i * w] * x + self.s[i * w] * y;
        }
        self.lrap[n - 1] = self.z[0];
    }

    fn check_lrap(&self) -> Result<()> {
        for (i, &v) in self.lrap.iter().enumerate() {
            if !(v.abs() > ZETA_EPS) {
                return Err(MapError::LrapSingular { link: i + 1, value: v }.into());
            }
        }
        Ok(())
    }

    // -------------------------------------------------------------- controller

    /// Controller step (allocating twin of [`Generic::controller_into`]).
    pub fn controller(&mut self, state: &[f64], u: [f64; 2]) -> Result<ControlOutput> {
        let mut out = ControlOutput::new(self.n);
        self.controller_into(state, u, &mut out)?;
        Ok(out)
    }

    /// f = ¹ẍ0 alone. It depends on θ, θ̇ and ζ^(0) only, so only the order-2 round of the
    /// schedule runs: θ̈_2..θ̈_n, with θ̈_1 irrelevant (it moves a perpendicular to link 1).
    pub fn f(&mut self, state: &[f64]) -> Result<f64> {
        let n = self.n;
        let w = self.w;
        self.load_state(state)?;
        self.order2_round();
        // the same singularity checks as the controller: every LRAP acceleration at t = 0
        self.check_lrap()?;
        let b = (n - 1) * w;
        let mut ax = self.z[0] * self.c[b];
        let mut ay = self.z[0] * self.s[b];
        for j in 0..n {
            ax -= 2.0 * self.l[j] * self.c[j * w + 2];
            ay -= 2.0 * self.l[j] * self.s[j * w + 2];
        }
        let v = self.c[0] * ax + self.s[0] * ay;
        check_output("f", &[v])?;
        Ok(v)
    }

    /// g = ¹ÿ0 for the input u.
    pub fn g(&mut self, state: &[f64], u: [f64; 2]) -> Result<f64> {
        let mut out = std::mem::take(&mut self.scratch);
        let res = self.controller_into(state, u, &mut out);
        let v = out.frame_acc[1];
        self.scratch = out;
        res.map(|_| v)
    }

    /// The dynamic linearizing controller (Eq. 33): with this base acceleration, CP_n^[2n+2] = u.
    pub fn controller_into(&mut self, state: &[f64], u: [f64; 2], out: &mut ControlOutput) -> Result<()> {
        let n = self.n;
        check_input("u", n, &u, 2)?;
        check_len_for("zeta_dot", n, &out.zeta_dot, 2 * n)?;
        self.load_state(state)?;
        self.taylor_schedule(state, true);
        self.check_lrap()?;
        let w = self.w;
        let b = (n - 1) * w;
        let (cn, sn) = (self.c[b], self.s[b]);
        // ξ^(2n) with θ_{1,2} = 0, and its slope in θ_{1,2} through the top-coefficient chain.
        let xi0 = self.xi(2 * n);
        let mut slope = jet::factorial(2 * n) * self.z[0];
        for i in 0..n - 1 {
            let m = 2 * i + 2;
            let cos = self.c[i * w] * self.c[(i + 1) * w] + self.s[i * w] * self.s[(i + 1) * w];
            slope *= self.lrap[i] / (self.dl[i * n + i + 1] * ((m + 1) * (m + 2)) as f64 * cos);
        }
        let xi_target = -sn * u[0] + cn * u[1];
        let t = (xi_target - xi0) / slope;
        self.th[2] = t;
        self.s[2] += t * self.c[0];
        self.c[2] -= t * self.s[0];
        // a = z e_n − Σ l_j e_j''  (= ẍ0 + g)
        let mut ax = self.z[0] * cn;
        let mut ay = self.z[0] * sn;
        for j in 0..n {
            ax -= 2.0 * self.l[j] * self.c[j * w + 2];
            ay -= 2.0 * self.l[j] * self.s[j * w + 2];
        }
        out.a = [ax, ay];
        let (c1, s1) = (self.c[0], self.s[0]);
        out.frame_acc = [c1 * ax + s1 * ay, -s1 * ax + c1 * ay];
        // ζ̇^(k) = ζ^(k+1) + θ̇_n ξ^(k), ζ^(2n) = e_n · u.
        let thd_n = state[Layout::new(n).theta_dot_at(n)];
        for k in 0..2 * n {
            let next = if k + 1 < 2 * n {
                state[Layout::new(n).zeta_at(k + 1)]
            } else {
                cn * u[0] + sn * u[1]
            };
            let xik = if k == 0 { 0.0 } else { self.xi(k) };
            out.zeta_dot[k] = next + thd_n * xik;
        }
        check_output("controller", &out.a)?;
        check_output("controller", &out.frame_acc)?;
        check_output("controller", &out.zeta_dot)?;
        Ok(())
    }
}
/// The robot constants the LRAP chain reads: n, the jet capacity w = 2n + 3, the (λ_ij − l_j)
/// table and g0.
pub(crate) struct Chain<'a> {
    pub n: usize,
    pub w: usize,
    pub dl: &'a [f64],
    pub g0: f64,
}

/// The chain's work jets, borrowed from their owner: Taylor coefficients of CP_n (xt, yt), of
/// A_n and A_i (anx, any, ax, ay), of |A_i|² and ζ_i (sq, zj), each of length ≥ w, and the unit
/// vectors e_i = (c, s), n rows of w.
pub(crate) struct ChainScratch<'s, T> {
    pub xt: &'s mut [T],
    pub yt: &'s mut [T],
    pub anx: &'s mut [T],
    pub any: &'s mut [T],
    pub ax: &'s mut [T],
    pub ay: &'s mut [T],
    pub sq: &'s mut [T],
    pub zj: &'s mut [T],
    pub c: &'s mut [T],
    pub s: &'s mut [T],
}

impl Chain<'_> {
    /// Jets of e_i for links `lowest..n` (Eq. 20 recursion); A_lowest stays in ax/ay; sets
    /// `lrap[i]` = ζ_i^(0). Fails on the first link whose |A_i| vanishes. Generic so that the
    /// plan optimiser can push dual numbers through the very recursion the maps use.
    pub(crate) fn run<T: Scalar>(
        &self,
        sigma: &[f64],
        cx: &[T],
        cy: &[T],
        lowest: usize,
        lrap: &mut [T],
        ws: ChainScratch<T>,
    ) -> Result<()> {
        let (n, w) = (self.n, self.w);
        jet::derivs_to_taylor(cx, &mut ws.xt[..w]);
        jet::derivs_to_taylor(cy, &mut ws.yt[..w]);
        // A_n = CP'' + g as a jet of order 2n.
        for k in 0..=2 * n {
            let f = ((k + 1) * (k + 2)) as f64;
            ws.anx[k] = ws.xt[k + 2] * f;
            ws.any[k] = ws.yt[k + 2] * f;
        }
        ws.any[0] += self.g0;
        for i in (lowest..n).rev() {
            let len = 2 * i + 3;
            // A_i = A_n + Σ_{j>i} (λ_ij − l_j) e_j''   (Eq. 20)
            for k in 0..len {
                let f = ((k + 1) * (k + 2)) as f64;
                let mut x = ws.anx[k];
                let mut y = ws.any[k];
                for j in i + 1..n {
                    let d = self.dl[i * n + j] * f;
                    x += ws.c[j * w + k + 2] * d;
                    y += ws.s[j * w + k + 2] * d;
                }
                ws.ax[k] = x;
                ws.ay[k] = y;
            }
            for k in 0..len {
                ws.sq[k] = jet::mul_coeff(ws.ax, ws.ax, k) + jet::mul_coeff(ws.ay, ws.ay, k);
            }
            let mag = ws.sq[0].re().sqrt();
            if !(mag > ZETA_EPS) {
                return Err(MapError::LrapSingular {
                    link: i + 1,
                    value: mag,
                }
                .into());
            }
            jet::sqrt_into(&ws.sq[..len], &mut ws.zj[..len]);
            let sg = if sigma[i] < 0.0 { -1.0 } else { 1.0 };
            for k in 0..len {
                ws.zj[k] *= sg;
            }
            lrap[i] = ws.zj[0];
            jet::div_into(&ws.ax[..len], &ws.zj[..len], &mut ws.c[i * w..i * w + len]);
            jet::div_into(&ws.ay[..len], &ws.zj[..len], &mut ws.s[i * w..i * w + len]);
        }
        Ok(())
    }
}
