//! The exception hierarchy `xynr.XynrError` and its subclasses, the mapping of the runtime's
//! errors onto it, and the guard that keeps a Rust panic from ever reaching Python as one.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use runtime::XynrError as E;
use std::panic::{catch_unwind, AssertUnwindSafe};

create_exception!(
    xynr,
    XynrError,
    PyException,
    "Base class of every error xynr raises; the message is the Rust library's, naming the field and a fix."
);
create_exception!(
    xynr,
    InputError,
    XynrError,
    "Bad input: a scenario file's shape or a field's value, a robot's data, or an array's shape or finiteness."
);
create_exception!(
    xynr,
    SingularityError,
    XynrError,
    "The motion or state meets a singularity: a vanishing LRAP acceleration, orthogonal links, an unreachable or singular base."
);
create_exception!(
    xynr,
    LimitError,
    XynrError,
    "The nominal plan breaks a [plan.limits] bound, or the plan optimiser finds no plan that meets them."
);
create_exception!(
    xynr,
    SimulationError,
    XynrError,
    "A closed-loop run stopped early (near a singularity, its base left its workspace, its step size collapsed, its step budget ran out or the commanded acceleration ran away) or failed its self-check: raised by Run.raise_for_status() and by any integrator failure."
);
create_exception!(
    xynr,
    NumericalError,
    XynrError,
    "A computation overflowed, or a matrix that physics says is positive definite was not."
);
create_exception!(xynr, FileError, XynrError, "A file could not be read or written.");
create_exception!(
    xynr,
    InternalError,
    XynrError,
    "A bug in xynr (a Rust panic, caught before it reached Python, or a state the library never leaves: a lock poisoned by an earlier panic, output it wrote and cannot read back); please report it with the input that caused it."
);

/// The Python exception for a runtime error (of any layer), carrying its message.
pub fn to_py(e: impl Into<E>) -> PyErr {
    let e = e.into();
    let msg = e.to_string();
    raise_as(&e, msg)
}

/// An exception of `e`'s class with the message `msg`. The class follows the error's layer; the
/// map layer splits into singularities and numerical failures, and a malformed scenario file
/// (a file-layer error) is bad input. Every variant is listed so that a new one needs a class.
fn raise_as(e: &E, msg: String) -> PyErr {
    use runtime::{FileError as F, InputError as I, MapError as M, PlanError as P, SimError as S};
    match e {
        E::Input(
            I::InvalidParameter { .. }
            | I::HingeViolated { .. }
            | I::WrongLength { .. }
            | I::Sweep { .. }
            | I::SweepTable(_)
            | I::NonFinite { .. },
        )
        | E::File(F::Scenario { .. }) => InputError::new_err(msg),
        E::Map(
            M::LrapSingular { .. }
            | M::OrthogonalLinks { .. }
            | M::Unreachable { .. }
            | M::KinematicSingularity { .. }
            | M::SerialSingularity { .. },
        )
        | E::Plan(P::PlanSingular { .. }) => SingularityError::new_err(msg),
        E::Plan(P::LimitViolated { .. } | P::RangeViolated { .. } | P::Infeasible { .. } | P::KeepOut { .. }) => {
            LimitError::new_err(msg)
        }
        E::Sim(
            S::StepSizeUnderflow { .. }
            | S::StepSizeCollapsed { .. }
            | S::StepBudget { .. }
            | S::TooManySteps { .. }
            | S::SimulationStopped { .. }
            | S::BaseLeftWorkspace { .. }
            | S::AccelerationLimit { .. },
        ) => SimulationError::new_err(msg),
        E::Map(M::Overflow { .. } | M::NotPositiveDefinite { .. }) => NumericalError::new_err(msg),
        E::File(F::Io { .. } | F::Stream { .. }) => FileError::new_err(msg),
    }
}

/// A shape or type problem found while converting Python input (named by the argument).
pub fn input(msg: impl Into<String>) -> PyErr {
    InputError::new_err(msg.into())
}

/// A state the extension never leaves unless xynr has a bug (a lock an earlier panic poisoned,
/// a CSV it wrote that is not text): `InternalError`, never the caller's `InputError`.
pub fn internal(msg: impl std::fmt::Display) -> PyErr {
    InternalError::new_err(format!(
        "internal error in xynr: {msg}; please report it with the input that caused it"
    ))
}

/// Runs `f`, turning a panic into `InternalError` so that no Rust panic reaches Python.
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r,
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(InternalError::new_err(format!(
                "internal error in xynr (a Rust panic): {what}; please report it with the input that caused it"
            )))
        }
    }
}

/// Registers the exception classes on the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("XynrError", py.get_type::<XynrError>())?;
    m.add("InputError", py.get_type::<InputError>())?;
    m.add("SingularityError", py.get_type::<SingularityError>())?;
    m.add("LimitError", py.get_type::<LimitError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("NumericalError", py.get_type::<NumericalError>())?;
    m.add("FileError", py.get_type::<FileError>())?;
    m.add("InternalError", py.get_type::<InternalError>())?;
    Ok(())
}
