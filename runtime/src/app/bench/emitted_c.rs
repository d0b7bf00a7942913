//! The emitted C flat map as a contestant of `xynr bench --c`: `generated/c/xynr_nN.c` compiled
//! by the system C compiler at bench time (`cc -std=c99 -O3 -fPIC -shared`, into the target
//! directory), loaded through [`crate::app::native`], checked to return the raw Rust module's
//! outputs bit for bit on every benchmark jet ([`Contestant::check`]), and timed in the same
//! rounds as the checked and raw Rust flat maps.

use std::path::{Path, PathBuf};

use anyhow::{bail, ensure, Context, Result};

use crate::app::bench::contestant::Contestant;
use crate::app::bench::inputs::Inputs;
use crate::app::native::{compile_shared, Library};

/// `int xynr_nN_flat_map(const xynr_nN_params *p, const double sigma[n], const double cx[2n+3],
/// const double cy[2n+3], xynr_nN_flat_map_out *out)`. The params struct is n + n² + 1 doubles
/// ([`crate::Robot::param_vector`]'s layout) and the out struct 8n + 12 doubles (q, q̇, the base
/// acceleration, a, the frame acceleration, θ̈, ζ_n^(k), ξ_n^(k), the LRAP accelerations), so
/// both pass as pointers to f64 arrays.
type FlatMapFn = unsafe extern "C" fn(*const f64, *const f64, *const f64, *const f64, *mut f64) -> i32;

/// The committed C source for n links (the path of this checkout, fixed at build time).
pub(crate) fn source_path(n: usize) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../generated/c")
        .join(format!("xynr_n{n}.c"))
}

/// Where the libraries go: `bench-c/` beside the running binary (target/release/ for
/// `cargo run --release`), so they stay inside the target directory.
fn library_dir() -> Result<PathBuf> {
    let exe = std::env::current_exe().context("cannot find the running binary's directory")?;
    Ok(exe.parent().unwrap_or(Path::new(".")).join("bench-c"))
}

/// Length of the emitted C's out struct, in doubles.
pub(crate) fn output_len(n: usize) -> usize {
    8 * n + 12
}

/// One compiled and loaded `xynr_nN_flat_map`, with the benchmark robot's parameters and the
/// outputs it must return.
pub(crate) struct CFlatMap {
    n: usize,
    flat_map: FlatMapFn,
    params: Vec<f64>,
    /// The raw Rust flat map's outputs per jet, in the C out struct's order.
    expected: Vec<Vec<f64>>,
    /// The out struct the calls write, [`output_len`] doubles.
    out: Vec<f64>,
    /// Keeps `flat_map` valid.
    _lib: Library,
}

impl CFlatMap {
    /// Compiles `generated/c/xynr_nN.c` into `bench-c/libxynr_nN.so` and loads it for the
    /// benchmark robot of `inp`, to return `expected` (the raw Rust flat map's outputs per jet,
    /// in the C out struct's order: [`crate::app::bench::raw::Raw::flat_map_outputs`]). Returns
    /// the map and the compiler's command line.
    pub(crate) fn build(inp: &Inputs, expected: Vec<Vec<f64>>) -> Result<(Self, String)> {
        let n = inp.robot.n();
        let src = source_path(n);
        ensure!(
            src.is_file(),
            "{} not found: emit it with `cargo run -p codegen -- --n {n} --lang c`",
            src.display()
        );
        let src = src.canonicalize().unwrap_or(src);
        let lib_path = library_dir()?.join(format!("libxynr_n{n}.so"));
        let line = compile_shared(&src, &lib_path)?;
        // SAFETY: the library is the project's emitted C (no initialisers), and the symbol is read
        // with the signature of its header (see `FlatMapFn`); it is called only through
        // `Contestant`, whose `check` tests every length first.
        let (lib, flat_map) = unsafe {
            let lib = Library::open(&lib_path)?;
            let f: FlatMapFn = lib.get(&format!("xynr_n{n}_flat_map"))?;
            (lib, f)
        };
        let map = CFlatMap {
            n,
            flat_map,
            params: inp.robot.param_vector(),
            expected,
            out: vec![0.0; output_len(n)],
            _lib: lib,
        };
        Ok((map, line))
    }
}

// SAFETY: `check` tests the lengths of σ, of every jet and of the expected outputs against
// those the C declares for n (the parameters and the out struct are sized for n at `build`).
unsafe impl Contestant for CFlatMap {
    /// Bit for bit: both are the same lowered program, so any difference is a bug or a compiler
    /// that contracts a·b + c.
    fn check(&mut self, inp: &Inputs) -> Result<()> {
        let n = self.n;
        let k = 2 * n + 3;
        ensure!(
            inp.robot.n() == n && inp.sigma.len() == n && self.expected.len() == inp.jets.len(),
            "emitted C for n = {n}, inputs for n = {}",
            inp.robot.n()
        );
        for (j, (cx, cy)) in inp.jets.iter().enumerate() {
            ensure!(
                cx.len() == k && cy.len() == k && self.expected[j].len() == self.out.len(),
                "jet {j} of n = {n} has the wrong length"
            );
            // SAFETY: the lengths were checked just above
            let status = unsafe { self.call_unchecked(&inp.sigma, cx, cy) };
            ensure!(status == 0, "emitted C flat map n = {n} returned {status} on jet {j}");
            let (out, want) = (&self.out, &self.expected[j]);
            if let Some(i) = (0..out.len()).find(|&i| out[i].to_bits() != want[i].to_bits()) {
                bail!(
                    "emitted C flat map n = {n}, jet {j}: output {i} is {:e}, the Rust module's {:e}: not bit-identical \
                     (is $CFLAGS contracting a*b+c into an FMA, e.g. -ffp-contract=fast or -ffast-math?)",
                    out[i],
                    want[i]
                );
            }
        }
        Ok(())
    }

    unsafe fn call_unchecked(&mut self, sigma: &[f64], cx: &[f64], cy: &[f64]) -> i32 {
        // SAFETY: the caller passes inputs `check` accepted: σ of n, jets of 2n + 3, and the out
        // struct was allocated for n
        unsafe {
            (self.flat_map)(
                self.params.as_ptr(),
                sigma.as_ptr(),
                cx.as_ptr(),
                cy.as_ptr(),
                self.out.as_mut_ptr(),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::bench::contestant::Verified;
    use crate::app::bench::inputs::inputs;
    use crate::app::bench::raw::Raw;

    /// The C of n = 1 and 2 compiles, loads and returns the Rust module's outputs bit for bit;
    /// one flipped bit in what it is compared with is reported with the output's index, and a
    /// jet of the wrong length is refused.
    #[test]
    fn the_emitted_c_equals_the_rust_bit_for_bit() {
        let cc = crate::app::native::c_compiler();
        if std::process::Command::new(&cc).arg("--version").output().is_err() {
            println!("SKIPPED: no C compiler ({cc})");
            return;
        }
        fn check<M: generated::Module>() {
            let inp = inputs(M::N, 8, 7).unwrap();
            let raw = Raw::<M>::new(&inp).unwrap();
            let (c, line) = CFlatMap::build(&inp, raw.flat_map_outputs().unwrap()).unwrap();
            assert!(line.contains("-std=c99 -O3"), "{line}");
            let mut v = Verified::verify(c, &inp).unwrap();
            assert!(v.time(1) > 0.0);
            let mut c = v.into_inner();
            let want = &mut c.expected[3][5];
            *want = f64::from_bits(want.to_bits() ^ 1);
            let e = format!("{:#}", Verified::verify(c, &inp).err().unwrap());
            assert!(e.contains("jet 3: output 5") && e.contains("not bit-identical"), "{e}");
            // inputs of another length are refused before the C is called
            let (c, _) = CFlatMap::build(&inp, raw.flat_map_outputs().unwrap()).unwrap();
            let mut short = inputs(M::N, 8, 7).unwrap();
            short.jets[2].0.pop();
            let e = format!("{:#}", Verified::verify(c, &short).err().unwrap());
            assert!(e.contains("jet 2 of n = ") && e.contains("wrong length"), "{e}");
        }
        check::<generated::n1::N1>();
        check::<generated::n2::N2>();
    }
}
