//! The `xynr._xynr` extension module: Python classes over the runtime (conversion only; the
//! numerics stay in `runtime`). The package `xynr` (xynr/__init__.py) re-exports it.

mod arm;
mod check;
mod convert;
mod errors;
mod overrides;
mod plan;
mod robot;
mod robust;
mod run;
mod scenario;
mod sweep;
mod tracker;

use pyo3::prelude::*;

#[pymodule]
fn _xynr(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<robot::Robot>()?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<plan::Plan>()?;
    m.add_class::<run::Run>()?;
    m.add_class::<check::Check>()?;
    m.add_class::<robust::Robust>()?;
    m.add_class::<arm::WholeRobot>()?;
    m.add_class::<tracker::Tracker>()?;
    m.add_function(wrap_pyfunction!(sweep::sweep_points, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_csv, m)?)?;
    // the n with a generated module (the maps use the generic code for any other n)
    m.add("SHIPPED", runtime::maps::shipped().to_vec())?;
    // the sweep table's numeric outputs in column order, so Python never keeps its own copy
    m.add("SWEEP_OUTPUTS", runtime::app::sweep::OUTPUTS.to_vec())?;
    Ok(())
}
