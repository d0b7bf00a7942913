//! CasADi's flat map as a contestant of `xynr bench --casadi DIR`: the shared libraries
//! `python/bench/casadi_flat_map.py` builds (CasADi's generated C, `cc -O3`), loaded through
//! [`crate::app::native`] and timed in the same rounds as xynr's checked and raw flat maps. Before it is
//! timed, its outputs are compared with xynr's on every benchmark input ([`Contestant::check`]),
//! so the time is that of the same map.

use std::path::{Path, PathBuf};

use anyhow::{bail, ensure, Context, Result};

use crate::app::bench::contestant::Contestant;
use crate::app::bench::inputs::Inputs;
use crate::app::native::Library;
use crate::maps::FlatOutput;
use crate::maps::{select, Impl};

/// `int f(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem)`.
type EvalFn = unsafe extern "C" fn(*const *const f64, *const *mut f64, *mut i64, *mut f64, i32) -> i32;
/// `int f_work(casadi_int* sz_arg, casadi_int* sz_res, casadi_int* sz_iw, casadi_int* sz_w)`.
type WorkFn = unsafe extern "C" fn(*mut i64, *mut i64, *mut i64, *mut i64) -> i32;
/// `casadi_int f_n_in(void)` and `f_n_out`.
type CountFn = unsafe extern "C" fn() -> i64;

/// CasADi's outputs, in the order of the script's `Function`: q, q̇, a, θ̈, LRAP ζ_i^(0).
const OUTPUTS: [&str; 5] = ["q", "qd", "a", "thdd", "lrap"];

/// One loaded `flat_map_nN` with its work arrays.
pub(crate) struct CasadiFlatMap {
    n: usize,
    form: Formulation,
    eval: EvalFn,
    /// Scratch the generated function needs (sizes from its `_work`).
    iw: Vec<i64>,
    w: Vec<f64>,
    /// p = [l, λ row-major, g0] of the robot `check` was given (empty before).
    params: Vec<f64>,
    /// The outputs the calls write: q, q̇, a, θ̈, LRAP ζ_i^(0) ([`CasadiFlatMap::buffers`]).
    out: [Vec<f64>; 5],
    /// Keeps `eval` valid; dropped last.
    _lib: Library,
}

/// How the script forms the time derivatives (its `--formulation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Formulation {
    /// Nested forward-mode differentiation along the jet (`jtimes`), as a symbolic tool does.
    Jtimes,
    /// The Leibniz recurrences of |A| and A / |A| written out (Taylor mode by hand).
    Leibniz,
    /// Jtimes with one robot's l, λ, g0 written as numbers, which CasADi folds into the code
    /// (the bench's robot, `codegen/robots/bench-nN.toml`); the function has no p input.
    Folded,
    /// Leibniz with the same numbers folded in: the strongest CasADi build.
    FoldedLeibniz,
}

impl Formulation {
    /// All four, in the order `xynr bench` prints them.
    pub const ALL: [Formulation; 4] = [
        Formulation::Jtimes,
        Formulation::Leibniz,
        Formulation::Folded,
        Formulation::FoldedLeibniz,
    ];

    /// The script's name for it.
    pub fn name(self) -> &'static str {
        match self {
            Formulation::Jtimes => "jtimes",
            Formulation::Leibniz => "leibniz",
            Formulation::Folded => "folded",
            Formulation::FoldedLeibniz => "folded_leibniz",
        }
    }

    /// Whether the function takes the robot's parameters as its first input (p); the folded
    /// ones have them as constants.
    fn takes_params(self) -> bool {
        matches!(self, Formulation::Jtimes | Formulation::Leibniz)
    }
}

/// The library the script writes for n links in formulation `f`.
pub(crate) fn library_path(dir: &Path, f: Formulation, n: usize) -> PathBuf {
    match f {
        Formulation::Jtimes => dir.join(format!("libcasadi_flat_map_n{n}.so")),
        Formulation::Leibniz => dir.join(format!("libcasadi_leibniz_flat_map_n{n}.so")),
        Formulation::Folded => dir.join(format!("libcasadi_folded_flat_map_n{n}.so")),
        Formulation::FoldedLeibniz => dir.join(format!("libcasadi_folded_leibniz_flat_map_n{n}.so")),
    }
}

impl CasadiFlatMap {
    /// Loads the library of `form` for n links from `dir`; an error says which file or symbol
    /// is missing.
    pub(crate) fn load(dir: &Path, form: Formulation, n: usize) -> Result<Self> {
        let path = library_path(dir, form, n);
        ensure!(
            path.is_file(),
            "{} not found: build it with `python3 python/bench/casadi_flat_map.py --out {} --n {n} --formulation {}`",
            path.display(),
            dir.display(),
            form.name()
        );
        let name = format!("flat_map_n{n}");
        // SAFETY: the library is CasADi's generated C, which runs no code when loaded; the
        // symbols are read with the signatures CasADi's code generator documents, and
        // `_int_size` is checked before anything passes a casadi_int.
        unsafe {
            let lib = Library::open(&path)?;
            // CasADi names this one after the C file's stem, the library's name without lib, .so
            let stem = path
                .file_stem()
                .and_then(|s| s.to_str())
                .unwrap_or("")
                .trim_start_matches("lib");
            let int_size: unsafe extern "C" fn() -> i32 = lib
                .get(&format!("{stem}_casadi_int_size"))
                .with_context(|| format!("{}: not a CasADi library for n = {n}", path.display()))?;
            ensure!(int_size() == 8, "{}: casadi_int is not 64-bit", path.display());
            let eval: EvalFn = lib.get(&name)?;
            let work: WorkFn = lib.get(&format!("{name}_work"))?;
            let n_in: CountFn = lib.get(&format!("{name}_n_in"))?;
            let n_out: CountFn = lib.get(&format!("{name}_n_out"))?;
            let inputs = if form.takes_params() { 4 } else { 3 };
            ensure!(
                n_in() == inputs && n_out() == OUTPUTS.len() as i64,
                "{}: expected {inputs} inputs and 5 outputs",
                path.display()
            );
            let (mut a, mut r, mut i, mut w) = (0i64, 0i64, 0i64, 0i64);
            ensure!(
                work(&mut a, &mut r, &mut i, &mut w) == 0,
                "{}: _work failed",
                path.display()
            );
            ensure!(
                a <= 8 && r <= 8,
                "{}: the CasADi function wants more than 8 argument or result slots",
                path.display()
            );
            Ok(CasadiFlatMap {
                n,
                form,
                eval,
                iw: vec![0; i.max(0) as usize],
                w: vec![0.0; w.max(0) as usize],
                params: Vec::new(),
                out: Self::buffers(n),
                _lib: lib,
            })
        }
    }

    /// The output buffers for n links, of the lengths the script's `Function` declares.
    fn buffers(n: usize) -> [Vec<f64>; 5] {
        [
            vec![0.0; n + 2],
            vec![0.0; n + 2],
            vec![0.0; 2],
            vec![0.0; n],
            vec![0.0; n],
        ]
    }
}

// SAFETY: `check` tests σ and every jet against the lengths the script's `Function` declares for
// n; the outputs are allocated for n at `load`, and iw, w have the sizes `_work` asked for.
unsafe impl Contestant for CasadiFlatMap {
    /// Against xynr's generic implementation, to a relative 1e-8 (CasADi's expressions round
    /// differently); keeps the robot's parameter vector for the timed calls.
    fn check(&mut self, inp: &Inputs) -> Result<()> {
        let n = self.n;
        let form = self.form.name();
        ensure!(
            inp.robot.n() == n && inp.sigma.len() == n,
            "CasADi library for n = {n}, inputs for n = {}",
            inp.robot.n()
        );
        self.params = inp.robot.param_vector();
        let mut gm = select(&inp.robot, Impl::Generic)?;
        let mut fo = FlatOutput::new(n);
        for (k, (cx, cy)) in inp.jets.iter().enumerate() {
            ensure!(
                cx.len() == 2 * n + 3 && cy.len() == 2 * n + 3,
                "jet {k} of n = {n} has the wrong length"
            );
            gm.flat_map_into(&inp.sigma, cx, cy, &mut fo)?;
            // SAFETY: σ and this jet have the lengths just checked
            let status = unsafe { self.call_unchecked(&inp.sigma, cx, cy) };
            ensure!(
                status == 0,
                "CasADi ({form}) flat map n = {n} returned {status} on jet {k}"
            );
            let want: [&[f64]; 5] = [&fo.q, &fo.qd, &fo.a, &fo.thdd, &fo.lrap];
            for ((name, got), want) in OUTPUTS.iter().zip(&self.out).zip(want) {
                for (i, (g, w)) in got.iter().zip(want).enumerate() {
                    let d = (g - w).abs() / 1f64.max(w.abs());
                    if !(d <= 1e-8) {
                        let hint = if self.form.takes_params() {
                            ""
                        } else {
                            " (built for another robot? the folded build must hold codegen/robots/bench-nN.toml's numbers)"
                        };
                        bail!("CasADi ({form}) flat map n = {n}, jet {k}: {name}[{i}] = {g:e}, xynr {w:e}: not the same map{hint}");
                    }
                }
            }
        }
        Ok(())
    }

    unsafe fn call_unchecked(&mut self, sigma: &[f64], cx: &[f64], cy: &[f64]) -> i32 {
        let mut arg = [std::ptr::null::<f64>(); 8];
        let mut res = [std::ptr::null_mut::<f64>(); 8];
        if self.form.takes_params() {
            arg[..4].copy_from_slice(&[self.params.as_ptr(), sigma.as_ptr(), cx.as_ptr(), cy.as_ptr()]);
        } else {
            arg[..3].copy_from_slice(&[sigma.as_ptr(), cx.as_ptr(), cy.as_ptr()]);
        }
        for (r, o) in res.iter_mut().zip(self.out.iter_mut()) {
            *r = o.as_mut_ptr();
        }
        // SAFETY: the caller passes inputs `check` accepted (which also set the parameters for
        // this robot); the outputs and iw, w were sized at `load`
        unsafe { (self.eval)(arg.as_ptr(), res.as_ptr(), self.iw.as_mut_ptr(), self.w.as_mut_ptr(), 0) }
    }
}
