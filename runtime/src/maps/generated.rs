//! [`Generated<M>`], the wrapper around one emitted straight-line module: it checks lengths
//! and input finiteness, the emitted code tests each denominator where it computes it
//! (returning a `Guard`), and the outputs are written straight into the caller's buffers and
//! checked for overflow.

use generated::{Arr, ControllerOut, FlatMapOut, Guard, Module, TrackOut};

use crate::error::{InputError, MapError, Result, XynrError};
use crate::maps::data::{flat_jet_len, state_jet_len, ControlOutput, FlatOutput, TrackStep};
use crate::maps::flat_maps::check_track_shapes;
use crate::maps::flat_maps::FlatMaps;
use crate::maps::generic::Generic;
use crate::model::robot::Robot;
use crate::validate::{check_axis_pair, check_input, check_output, nonfinite_flags};

/// The library error for a guard an emitted function reported.
pub(crate) fn guard_error(g: Guard) -> XynrError {
    match g {
        Guard::Lrap { link, value } => MapError::LrapSingular { link, value }.into(),
        Guard::Orthogonal { link, cos } => MapError::OrthogonalLinks { link, cos }.into(),
        Guard::Overflow => MapError::Overflow { what: "flat map" }.into(),
    }
}

/// Non-zero when some entry of the fixed-size array is not finite (the length is a constant
/// here, so the check unrolls into straight-line vector code with no loop).
#[inline]
fn flags<A: Arr>(a: &A) -> u64 {
    nonfinite_flags(a.as_ref())
}

/// A length- and finiteness-checked input viewed as the module's array (no copy).
#[inline]
fn input<'a, A: Arr>(what: &'static str, n: usize, v: &'a [f64]) -> Result<&'a A> {
    match A::from_ref(v) {
        Some(a) if flags(a) == 0 => Ok(a),
        _ => Err(check_input(what, n, v, A::LEN)
            .err()
            .map_or(MapError::Overflow { what }.into(), Into::into)),
    }
}

/// A length-checked output buffer viewed as the module's array (no copy).
fn output<'a, A: Arr>(what: &'static str, n: usize, v: &'a mut [f64]) -> Result<&'a mut A> {
    // the error is built only on failure: `ok_or` built and dropped one per buffer per call
    let got = v.len();
    A::from_mut(v).ok_or_else(|| {
        InputError::WrongLength {
            what,
            n: Some(n),
            expected: A::LEN,
            got,
        }
        .into()
    })
}

/// The wrapper around one emitted module `M` (any n that `codegen` emitted): checks lengths and
/// input finiteness once, lets the emitted function test its own denominators in line and write
/// straight into the caller's buffers, then checks the outputs for overflow in one pass.
#[derive(Debug, Clone, Copy)]
pub struct Generated<M: Module> {
    p: M::Params,
}

impl<M: Module> Generated<M> {
    /// Parameters from a validated robot with `M::N` passive links.
    pub fn new(robot: &Robot) -> Result<Self> {
        let n = robot.n();
        if n != M::N {
            return Err(InputError::WrongLength {
                what: "passive links",
                n: Some(n),
                expected: M::N,
                got: n,
            }
            .into());
        }
        // Reuse the generic constructor's parameter checks (pivot λ ≠ l).
        Generic::new(robot)?;
        let l = M::Links::from_ref(robot.l()).ok_or(InputError::WrongLength {
            what: "link spacings",
            n: Some(n),
            expected: M::N,
            got: robot.l().len(),
        })?;
        Ok(Generated {
            p: M::params(l, &|i, j| robot.lambda(i, j), robot.g0()),
        })
    }

    /// The emitted module's parameters (to call its raw functions directly).
    pub fn params(&self) -> &M::Params {
        &self.p
    }
}

impl<M: Module> FlatMaps for Generated<M> {
    fn n(&self) -> usize {
        M::N
    }
    fn kind(&self) -> &'static str {
        "generated"
    }
    fn flat_map_into(&mut self, sigma: &[f64], cx: &[f64], cy: &[f64], out: &mut FlatOutput) -> Result<()> {
        let n = M::N;
        // One branch for the three inputs' lengths and finiteness; the per-input checks (in the
        // generic implementation's order) only run to name what failed.
        let (Some(jx), Some(jy), Some(sig)) = (
            M::FlatJet::from_ref(cx),
            M::FlatJet::from_ref(cy),
            M::Links::from_ref(sigma),
        ) else {
            return Err(first_input_error(n, sigma, cx, cy));
        };
        if flags(jx) | flags(jy) | flags(sig) != 0 {
            return Err(first_input_error(n, sigma, cx, cy));
        }
        let mut sg = M::Links::zeroed();
        for (d, &s) in sg.as_mut().iter_mut().zip(sig.as_ref()) {
            *d = if s < 0.0 { -1.0 } else { 1.0 };
        }
        // One branch for the six buffers' lengths too; `check_shape` names the first wrong one.
        let FlatOutput {
            q,
            qd,
            base_acc,
            a,
            frame_acc,
            thdd,
            zeta,
            xi,
            lrap,
        } = out;
        let (Some(q), Some(qd), Some(thdd), Some(zeta), Some(xi), Some(lrap)) = (
            M::Q::from_mut(q),
            M::Q::from_mut(qd),
            M::Links::from_mut(thdd),
            M::Zeta::from_mut(zeta),
            M::Zeta::from_mut(xi),
            M::Links::from_mut(lrap),
        ) else {
            return Err(flat_output_error(n, out));
        };
        // The emitted flat map tests its outputs for overflow itself (`Guard::Overflow`), on the
        // values before it stores them: reading the stores back here cost more than the test.
        let view = FlatMapOut {
            q,
            qd,
            thdd,
            zeta,
            xi,
            lrap,
            base_acc,
            a,
            frame_acc,
        };
        M::flat_map(&self.p, &sg, jx, jy, view).map_err(guard_error)
    }
    fn state_to_flat_into(&mut self, state: &[f64], cx: &mut [f64], cy: &mut [f64]) -> Result<()> {
        let n = M::N;
        let len = state_jet_len(n);
        check_axis_pair("cx/cy", n, cx, cy, len)?;
        let s = input::<M::State>("state", n, state)?;
        let (x, y): (&mut M::StateJet, &mut M::StateJet) = (output("cx", n, cx)?, output("cy", n, cy)?);
        M::state_to_flat(&self.p, s, &mut *x, &mut *y).map_err(guard_error)?;
        if flags(x) | flags(y) == 0 {
            Ok(())
        } else {
            Err(MapError::Overflow { what: "reverse map" }.into())
        }
    }
    fn controller_into(&mut self, state: &[f64], u: [f64; 2], out: &mut ControlOutput) -> Result<()> {
        let n = M::N;
        check_input("u", n, &u, 2)?;
        let zeta_dot: &mut M::ZetaDot = output("zeta_dot", n, &mut out.zeta_dot)?;
        let s = input::<M::State>("state", n, state)?;
        M::controller(
            &self.p,
            s,
            &u,
            ControllerOut {
                a: &mut out.a,
                frame_acc: &mut out.frame_acc,
                zeta_dot: &mut *zeta_dot,
            },
        )
        .map_err(guard_error)?;
        if flags(&out.a) | flags(&out.frame_acc) | flags(zeta_dot) == 0 {
            Ok(())
        } else {
            Err(MapError::Overflow { what: "controller" }.into())
        }
    }
    fn f(&mut self, state: &[f64]) -> Result<f64> {
        let s = input::<M::State>("state", M::N, state)?;
        let v = M::f(&self.p, s).map_err(guard_error)?;
        check_output("f", &[v])?;
        Ok(v)
    }
    fn g(&mut self, state: &[f64], u: [f64; 2]) -> Result<f64> {
        check_input("u", M::N, &u, 2)?;
        let s = input::<M::State>("state", M::N, state)?;
        let v = M::g(&self.p, s, &u).map_err(guard_error)?;
        check_output("g", &[v])?;
        Ok(v)
    }
    fn track_step_into(
        &mut self,
        state: &[f64],
        reference: [&[f64]; 2],
        gains: &[f64],
        out: &mut TrackStep,
    ) -> Result<()> {
        // One branch for every length and the state's finiteness (this runs at every stage of
        // the closed loop); the checks of state_to_flat_into, then controller_into, in their
        // order, only run to name what failed.
        let n = M::N;
        let TrackStep {
            cp: [cx, cy],
            u,
            a,
            frame_acc,
            zeta_dot,
        } = out;
        let (Some(s), Some(r0), Some(r1), Some(k), Some(x), Some(y), Some(zd)) = (
            M::State::from_ref(state).filter(|s| flags(*s) == 0),
            M::FlatJet::from_ref(reference[0]),
            M::FlatJet::from_ref(reference[1]),
            M::StateJet::from_ref(gains),
            M::StateJet::from_mut(cx),
            M::StateJet::from_mut(cy),
            M::ZetaDot::from_mut(zeta_dot),
        ) else {
            return Err(track_input_error::<M>(state, reference, gains, out));
        };
        let r = [r0, r1];
        let view = TrackOut {
            cp: [&mut *x, &mut *y],
            u: &mut *u,
            a: &mut *a,
            frame_acc: &mut *frame_acc,
            zeta_dot: &mut *zd,
        };
        M::track_step(&self.p, s, r, k, view).map_err(guard_error)?;
        if flags(x) | flags(y) | flags(u) | flags(a) | flags(frame_acc) | flags(zd) == 0 {
            return Ok(());
        }
        // Name what overflowed, in the sequential route's order.
        check_output("reverse map", &out.cp[0])?;
        check_output("reverse map", &out.cp[1])?;
        check_input("u", n, &out.u, 2)?;
        check_output("controller", &out.a)?;
        check_output("controller", &out.frame_acc)?;
        check_output("controller", &out.zeta_dot)
    }
}

/// The closed-loop step's input error: the shapes (`check_track_shapes`), then the state's
/// length and finiteness, in the order the sequential route checks them.
#[cold]
fn track_input_error<M: Module>(
    state: &[f64],
    reference: [&[f64]; 2],
    gains: &[f64],
    out: &mut TrackStep,
) -> XynrError {
    let n = M::N;
    let first = check_track_shapes(n, reference, gains, out)
        .and_then(|()| input::<M::State>("state", n, state).map(|_| ()))
        .and_then(|()| output_ref::<M::FlatJet>("reference", n, reference[0]).map(|_| ()))
        .and_then(|()| output_ref::<M::FlatJet>("reference", n, reference[1]).map(|_| ()))
        .and_then(|()| output_ref::<M::StateJet>("gains", n, gains).map(|_| ()))
        .and_then(|()| output::<M::StateJet>("cx/cy", n, &mut out.cp[0]).map(|_| ()))
        .and_then(|()| output::<M::StateJet>("cx/cy", n, &mut out.cp[1]).map(|_| ()))
        .and_then(|()| output::<M::ZetaDot>("zeta_dot", n, &mut out.zeta_dot).map(|_| ()));
    first
        .err()
        .unwrap_or_else(|| MapError::Overflow { what: "state" }.into())
}

/// The flat map's input error, in the generic implementation's order (cx, cy, sigma).
#[cold]
fn first_input_error(n: usize, sigma: &[f64], cx: &[f64], cy: &[f64]) -> XynrError {
    let r = check_input("cx", n, cx, flat_jet_len(n))
        .and_then(|()| check_input("cy", n, cy, flat_jet_len(n)))
        .and_then(|()| check_input("sigma", n, sigma, n));
    r.err()
        .map_or(MapError::Overflow { what: "flat map input" }.into(), Into::into)
}

/// The flat map's output-length error (`FlatOutput::check_shape` names the first wrong buffer).
#[cold]
fn flat_output_error(n: usize, out: &FlatOutput) -> XynrError {
    out.check_shape(n).err().unwrap_or(
        MapError::Overflow {
            what: "flat map output",
        }
        .into(),
    )
}

/// A length-checked input viewed as the module's array, without the finiteness check (the
/// tracking law's non-finite reference or gains show up as a non-finite u, as in the generic route).
fn output_ref<'a, A: Arr>(what: &'static str, n: usize, v: &'a [f64]) -> Result<&'a A> {
    A::from_ref(v).ok_or_else(|| {
        InputError::WrongLength {
            what,
            n: Some(n),
            expected: A::LEN,
            got: v.len(),
        }
        .into()
    })
}
