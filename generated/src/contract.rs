//! The contract every emitted module `nN` implements ([`Module`]), the guard error the emitted
//! functions return, and the output views they write through. The one hand-written file of this
//! crate: `codegen` emits the modules and `lib.rs` (with [`crate::for_each_module!`]) against it.
//! Also [`math`], the one place that chooses std's or `libm`'s transcendentals for the
//! `#![no_std]` crate.

use core::fmt::{self, Debug, Display};

/// The floating-point functions the emitted code calls, by feature: std's (the platform's libm,
/// exactly the calls `f64::sqrt` etc. make) with the default `std` feature, the `libm` crate's
/// without it (`no_std` firmware). One shim, not a `cfg` in every emitted line, so that the
/// emitted files are the same for both builds and the freshness check covers both.
/// (`abs` too: `f64::abs` is in `core` only since Rust 1.85, after this workspace's MSRV.)
pub mod math {
    /// |x|.
    #[inline(always)]
    pub fn abs(x: f64) -> f64 {
        #[cfg(feature = "std")]
        return x.abs();
        #[cfg(not(feature = "std"))]
        return libm::fabs(x);
    }
    /// √x (NaN for x < 0).
    #[inline(always)]
    pub fn sqrt(x: f64) -> f64 {
        #[cfg(feature = "std")]
        return x.sqrt();
        #[cfg(not(feature = "std"))]
        return libm::sqrt(x);
    }
    /// sin x.
    #[inline(always)]
    pub fn sin(x: f64) -> f64 {
        #[cfg(feature = "std")]
        return x.sin();
        #[cfg(not(feature = "std"))]
        return libm::sin(x);
    }
    /// cos x.
    #[inline(always)]
    pub fn cos(x: f64) -> f64 {
        #[cfg(feature = "std")]
        return x.cos();
        #[cfg(not(feature = "std"))]
        return libm::cos(x);
    }
    /// (sin x, cos x).
    #[inline(always)]
    pub fn sin_cos(x: f64) -> (f64, f64) {
        #[cfg(feature = "std")]
        return x.sin_cos();
        #[cfg(not(feature = "std"))]
        return libm::sincos(x);
    }
    /// x − x: +0 for finite x, NaN for ±∞ and NaN. A sum of these is +0 exactly when every term's
    /// x is finite (the emitted flat map's output test: one subtraction and one addition per
    /// value, on values still in registers).
    #[inline(always)]
    #[allow(clippy::eq_op)]
    pub fn zero_if_finite(x: f64) -> f64 {
        x - x
    }
    /// atan2(y, x) in (−π, π].
    #[inline(always)]
    pub fn atan2(y: f64, x: f64) -> f64 {
        #[cfg(feature = "std")]
        return y.atan2(x);
        #[cfg(not(feature = "std"))]
        return libm::atan2(y, x);
    }
}

/// An LRAP acceleration |ζ_i^(0)| (or |A_i| in the flat map) at or below this is singular.
pub const ZETA_EPS: f64 = 1e-9;
/// A |cos(θ_i − θ_{i+1})| at or below this is singular (adjacent links orthogonal).
pub const COS_EPS: f64 = 1e-9;

/// Why an emitted function stopped: a denominator it found at (or numerically at) zero, each
/// tested where it is computed, before anything divides by it (the function returns at the first
/// that fails); or, for the flat map, an output that overflowed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Guard {
    /// The LRAP acceleration of link `link` (1-based): in the flat map |A_i| ≤ [`ZETA_EPS`]
    /// (`value` = |A_i|, Eq. 36), in the state-based functions |ζ_i^(0)| ≤ [`ZETA_EPS`]
    /// (`value` = ζ_i^(0), signed). NaN fails too.
    Lrap {
        /// 1-based link number.
        link: usize,
        /// The value that failed.
        value: f64,
    },
    /// Links `link` and `link + 1` (1-based) are orthogonal: |cos(θ_i − θ_{i+1})| ≤ [`COS_EPS`],
    /// so the pivot (λ_{i,i+1} − l_{i+1})·cos(θ_i − θ_{i+1}) of the reverse map vanishes.
    Orthogonal {
        /// 1-based number of the inner link.
        link: usize,
        /// cos(θ_i − θ_{i+1}).
        cos: f64,
    },
    /// An output of [`Module::flat_map`] is not finite although its inputs are: the jet is too
    /// large, or a denominator just above its guard made a quotient overflow. Nothing is written.
    Overflow,
}

impl Display for Guard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Guard::Lrap { link, value } => write!(
                f,
                "LRAP acceleration of link {link} is singular (|{value:e}| <= {ZETA_EPS:e})"
            ),
            Guard::Orthogonal { link, cos } => {
                write!(
                    f,
                    "links {link} and {} are orthogonal (|cos| = |{cos:e}| <= {COS_EPS:e})",
                    link + 1
                )
            }
            Guard::Overflow => f.write_str("an output overflowed (not finite)"),
        }
    }
}

/// Only with `std`: `core::error::Error` is stable from Rust 1.81, after this workspace's MSRV.
#[cfg(feature = "std")]
impl std::error::Error for Guard {}

/// A fixed-length array of f64: every input and output of the emitted functions is one.
pub trait Arr: Copy + Debug + PartialEq + Send + Sync + 'static + AsRef<[f64]> + AsMut<[f64]> {
    /// Its length.
    const LEN: usize;
    /// All zeros.
    fn zeroed() -> Self;
    /// A slice of exactly `LEN` values viewed as this array (no copy); `None` on another length.
    fn from_ref(s: &[f64]) -> Option<&Self>;
    /// Mutable twin of [`Arr::from_ref`].
    fn from_mut(s: &mut [f64]) -> Option<&mut Self>;
}

impl<const K: usize> Arr for [f64; K] {
    const LEN: usize = K;
    fn zeroed() -> Self {
        [0.0; K]
    }
    fn from_ref(s: &[f64]) -> Option<&Self> {
        s.try_into().ok()
    }
    fn from_mut(s: &mut [f64]) -> Option<&mut Self> {
        s.try_into().ok()
    }
}

/// One emitted module: the straight-line functions for `N` passive links with fixed-size
/// inputs and outputs. Layouts are those of `runtime::maps` (plain derivatives, not Taylor
/// coefficients; extended state `[x0, y0, θ_1..θ_n, ẋ0, ẏ0, θ̇_1..θ̇_n, ζ_n^(0)..ζ_n^(2n−1)]`).
/// Every function tests its denominators in line and returns the first [`Guard`] that fails;
/// it never panics and never allocates. Finite inputs far from a singularity can still
/// overflow: the flat map tests its outputs itself ([`Guard::Overflow`]); callers of the other
/// functions check their outputs for finiteness.
pub trait Module: Copy + Default + Debug + Send + Sync + 'static {
    /// Number of passive links.
    const N: usize;
    /// Robot parameters l_i, λ_ij, g0.
    type Params: Copy + Debug + PartialEq + Send + Sync + 'static;
    /// `[f64; N]`: branch signs, θ̈, LRAP accelerations.
    type Links: Arr;
    /// `[f64; N + 2]`: q and q̇.
    type Q: Arr;
    /// `[f64; 2N + 1]`: ζ_n^(0..2n) and ξ_n^(0..2n).
    type Zeta: Arr;
    /// `[f64; 2N]`: d/dt ζ_n^(0..2n−1).
    type ZetaDot: Arr;
    /// `[f64; 2N + 3]`: a CP_n jet of orders 0..=2n+2 (flat-map input, tracking reference).
    type FlatJet: Arr;
    /// `[f64; 2N + 2]`: a CP_n jet of orders 0..=2n+1 (reverse-map output, tracking gains).
    type StateJet: Arr;
    /// `[f64; 4N + 4]`: the extended state.
    type State: Arr;

    /// Parameters from the joint spacings `l` and λ_ij = `lambda(i, j)` (0-based; only i < j is read).
    fn params(l: &Self::Links, lambda: &dyn Fn(usize, usize) -> f64, g0: f64) -> Self::Params;
    /// The parameters' g0 (the on-board tracker adds it to the predicted ÿ_n in ζ_n^(0), Eq. 26).
    fn g0(p: &Self::Params) -> f64;
    /// Flat map: CP_n jet → q, q̇, base acceleration, ζ, ξ, LRAP accelerations (ALGORITHM.md).
    fn flat_map(
        p: &Self::Params,
        sigma: &Self::Links,
        cx: &Self::FlatJet,
        cy: &Self::FlatJet,
        out: FlatMapOut<'_, Self>,
    ) -> Result<(), Guard>;
    /// Reverse map: extended state → CP_n derivatives 0..=2n+1 (Eqs. 22, 26, 28).
    fn state_to_flat(
        p: &Self::Params,
        state: &Self::State,
        cx: &mut Self::StateJet,
        cy: &mut Self::StateJet,
    ) -> Result<(), Guard>;
    /// f = ¹ẍ0 of Eq. (33).
    fn f(p: &Self::Params, state: &Self::State) -> Result<f64, Guard>;
    /// g = ¹ÿ0 of Eq. (33) for the input u.
    fn g(p: &Self::Params, state: &Self::State, u: &[f64; 2]) -> Result<f64, Guard>;
    /// One controller step (Eq. 33): a, (f, g), ζ̇.
    fn controller(
        p: &Self::Params,
        state: &Self::State,
        u: &[f64; 2],
        out: ControllerOut<'_, Self>,
    ) -> Result<(), Guard>;
    /// One closed-loop right-hand side: reverse map, tracking law (Eqs. 41–42), controller.
    fn track_step(
        p: &Self::Params,
        state: &Self::State,
        reference: [&Self::FlatJet; 2],
        gains: &Self::StateJet,
        out: TrackOut<'_, Self>,
    ) -> Result<(), Guard>;
}

/// Where [`Module::flat_map`] writes (the caller's buffers).
#[derive(Debug)]
pub struct FlatMapOut<'a, M: Module> {
    /// Configuration q = (x0, y0, θ_1..θ_n); θ_i = atan2(s_i, c_i) in (−π, π].
    pub q: &'a mut M::Q,
    /// Velocity q̇ = (ẋ0, ẏ0, θ̇_1..θ̇_n).
    pub qd: &'a mut M::Q,
    /// Base acceleration (ẍ0, ÿ0).
    pub base_acc: &'a mut [f64; 2],
    /// Acceleration input with gravity folded in, a = (ẍ0, ÿ0 + g0).
    pub a: &'a mut [f64; 2],
    /// a in the frame of link 1: (¹ẍ0, ¹ÿ0) = (f, g).
    pub frame_acc: &'a mut [f64; 2],
    /// Passive accelerations θ̈_1..θ̈_n.
    pub thdd: &'a mut M::Links,
    /// Controller states ζ_n^(0..2n) (Eq. 28); ζ_n^(2n) = c_n u_x + s_n u_y.
    pub zeta: &'a mut M::Zeta,
    /// ξ_n^(0..2n) (Eq. 28); `xi[0]` = 0.
    pub xi: &'a mut M::Zeta,
    /// LRAP accelerations ζ_i^(0) = σ_i |A_i|, i = 1..n.
    pub lrap: &'a mut M::Links,
}

/// Where [`Module::controller`] writes.
#[derive(Debug)]
pub struct ControllerOut<'a, M: Module> {
    /// Base acceleration input a = (a_x, a_y) = R(θ_1)·(f, g) = (ẍ0, ÿ0 + g0).
    pub a: &'a mut [f64; 2],
    /// (¹ẍ0, ¹ÿ0) = (f, g).
    pub frame_acc: &'a mut [f64; 2],
    /// d/dt ζ_n^(0..2n−1) (Eq. 33).
    pub zeta_dot: &'a mut M::ZetaDot,
}

/// Where [`Module::track_step`] writes.
#[derive(Debug)]
pub struct TrackOut<'a, M: Module> {
    /// The actual CP_n derivatives 0..=2n+1 (the reverse map), x then y.
    pub cp: [&'a mut M::StateJet; 2],
    /// The new input `u[axis] = reference[axis][2n+2] + Σ_j gains[j]·(reference[axis][j] − cp[axis][j])`.
    pub u: &'a mut [f64; 2],
    /// Base acceleration input a = (ẍ0, ÿ0 + g0), as [`ControllerOut::a`].
    pub a: &'a mut [f64; 2],
    /// (¹ẍ0, ¹ÿ0) = (f, g).
    pub frame_acc: &'a mut [f64; 2],
    /// d/dt ζ_n^(0..2n−1) (Eq. 33).
    pub zeta_dot: &'a mut M::ZetaDot,
}

/// Owned storage for a [`FlatMapOut`] (tests, benchmarks, callers without their own buffers).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatMapBuf<M: Module> {
    /// See [`FlatMapOut::q`].
    pub q: M::Q,
    /// See [`FlatMapOut::qd`].
    pub qd: M::Q,
    /// See [`FlatMapOut::base_acc`].
    pub base_acc: [f64; 2],
    /// See [`FlatMapOut::a`].
    pub a: [f64; 2],
    /// See [`FlatMapOut::frame_acc`].
    pub frame_acc: [f64; 2],
    /// See [`FlatMapOut::thdd`].
    pub thdd: M::Links,
    /// See [`FlatMapOut::zeta`].
    pub zeta: M::Zeta,
    /// See [`FlatMapOut::xi`].
    pub xi: M::Zeta,
    /// See [`FlatMapOut::lrap`].
    pub lrap: M::Links,
}

impl<M: Module> Default for FlatMapBuf<M> {
    fn default() -> Self {
        let z2 = [0.0; 2];
        FlatMapBuf {
            q: Arr::zeroed(),
            qd: Arr::zeroed(),
            base_acc: z2,
            a: z2,
            frame_acc: z2,
            thdd: Arr::zeroed(),
            zeta: Arr::zeroed(),
            xi: Arr::zeroed(),
            lrap: Arr::zeroed(),
        }
    }
}

impl<M: Module> FlatMapBuf<M> {
    /// The view [`Module::flat_map`] writes through.
    pub fn out(&mut self) -> FlatMapOut<'_, M> {
        FlatMapOut {
            q: &mut self.q,
            qd: &mut self.qd,
            base_acc: &mut self.base_acc,
            a: &mut self.a,
            frame_acc: &mut self.frame_acc,
            thdd: &mut self.thdd,
            zeta: &mut self.zeta,
            xi: &mut self.xi,
            lrap: &mut self.lrap,
        }
    }

    /// Every output, in the order of the fields here and of the emitted C's
    /// `xynr_nN_flat_map_out` (`.concat()` gives the C struct's doubles).
    pub fn fields(&self) -> [&[f64]; 9] {
        [
            self.q.as_ref(),
            self.qd.as_ref(),
            &self.base_acc,
            &self.a,
            &self.frame_acc,
            self.thdd.as_ref(),
            self.zeta.as_ref(),
            self.xi.as_ref(),
            self.lrap.as_ref(),
        ]
    }
}

/// Owned storage for a [`ControllerOut`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControllerBuf<M: Module> {
    /// See [`ControllerOut::a`].
    pub a: [f64; 2],
    /// See [`ControllerOut::frame_acc`].
    pub frame_acc: [f64; 2],
    /// See [`ControllerOut::zeta_dot`].
    pub zeta_dot: M::ZetaDot,
}

impl<M: Module> Default for ControllerBuf<M> {
    fn default() -> Self {
        ControllerBuf {
            a: [0.0; 2],
            frame_acc: [0.0; 2],
            zeta_dot: Arr::zeroed(),
        }
    }
}

impl<M: Module> ControllerBuf<M> {
    /// The view [`Module::controller`] writes through.
    pub fn out(&mut self) -> ControllerOut<'_, M> {
        ControllerOut {
            a: &mut self.a,
            frame_acc: &mut self.frame_acc,
            zeta_dot: &mut self.zeta_dot,
        }
    }
}

/// Owned storage for a [`TrackOut`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackBuf<M: Module> {
    /// See [`TrackOut::cp`].
    pub cp: [M::StateJet; 2],
    /// See [`TrackOut::u`].
    pub u: [f64; 2],
    /// See [`TrackOut::a`].
    pub a: [f64; 2],
    /// See [`TrackOut::frame_acc`].
    pub frame_acc: [f64; 2],
    /// See [`TrackOut::zeta_dot`].
    pub zeta_dot: M::ZetaDot,
}

impl<M: Module> Default for TrackBuf<M> {
    fn default() -> Self {
        TrackBuf {
            cp: [Arr::zeroed(), Arr::zeroed()],
            u: [0.0; 2],
            a: [0.0; 2],
            frame_acc: [0.0; 2],
            zeta_dot: Arr::zeroed(),
        }
    }
}

impl<M: Module> TrackBuf<M> {
    /// The view [`Module::track_step`] writes through.
    pub fn out(&mut self) -> TrackOut<'_, M> {
        let [cx, cy] = &mut self.cp;
        TrackOut {
            cp: [cx, cy],
            u: &mut self.u,
            a: &mut self.a,
            frame_acc: &mut self.frame_acc,
            zeta_dot: &mut self.zeta_dot,
        }
    }
}
