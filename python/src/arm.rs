//! `xynr.WholeRobot`: a scenario's whole robot (arm with its inertia and the passive chain) for
//! its joint torques, its equations of motion and its MuJoCo / URDF description, on a two-joint
//! base or a serial one of three or more joints (its links' masses from `[robot.base.jointK]`;
//! without them the arm is massless).

use crate::convert::array;
use crate::errors::{guard, input, to_py};
use crate::scenario::Scenario;
use pyo3::prelude::*;
use runtime::model::describe::Description;
use runtime::model::describe_serial::SerialDescription;
use runtime::model::{AnyBase, ArmDynamics, ArmInertia, ChainPlant, SerialDynamics};

/// The dynamics of either kind of base.
enum Dynamics {
    Two(ArmDynamics),
    Serial(SerialDynamics),
}

/// The whole robot of a scenario in the coordinates x = (q1..qm, theta_1..theta_n): the m base
/// joints and the absolute angles of the passive links.
#[pyclass(module = "xynr")]
pub struct WholeRobot {
    dynamics: Dynamics,
    arm: Option<ArmInertia>,
    sc: runtime::app::Scenario,
}

fn fixed2(what: &str, v: &[f64]) -> PyResult<[f64; 2]> {
    <[f64; 2]>::try_from(v).map_err(|_| input(format!("{what}: expected 2 values, got {}", v.len())))
}

#[pymethods]
impl WholeRobot {
    /// The whole robot of `scenario` (its `[robot.base.joint1]`, `[robot.base.joint2]` masses;
    /// on a serial base `[robot.base.joint1]` ... `[robot.base.jointM]`; without them the arm is
    /// massless).
    #[new]
    fn new(scenario: PyRef<'_, Scenario>) -> PyResult<WholeRobot> {
        let sc = scenario.parts().0.clone();
        let plant = ChainPlant::from_robot(&sc.robot);
        let dynamics = match &sc.base {
            AnyBase::Two(base) => Dynamics::Two(ArmDynamics::new(*base, sc.arm, plant).map_err(to_py)?),
            AnyBase::Serial(s) => {
                Dynamics::Serial(SerialDynamics::new(s.base.clone(), s.inertia.clone(), plant).map_err(to_py)?)
            }
        };
        Ok(WholeRobot {
            dynamics,
            arm: sc.arm,
            sc,
        })
    }

    /// Number of passive links n.
    #[getter]
    fn n(&self) -> usize {
        self.sc.robot.n()
    }

    /// The base's kind: "RR", "RP", "PR" or "PP", or a serial base's joint letters ("RRR",
    /// "PPR", ...; joint 1 first; R revolute, P prismatic).
    #[getter]
    fn kind(&self) -> String {
        self.sc.base.name()
    }

    /// Number of actuated joints m.
    #[getter]
    fn m(&self) -> usize {
        self.sc.base.m()
    }

    /// True when the arm's masses are given.
    #[getter]
    fn has_arm_masses(&self) -> bool {
        match self.sc.base.serial() {
            Some(s) => s.inertia.is_some(),
            None => self.arm.is_some(),
        }
    }

    /// The (m+n) x (m+n) mass matrix at joints `q` (m) and passive angles `theta` (n).
    fn mass_matrix<'py>(&mut self, py: Python<'py>, q: Vec<f64>, theta: Vec<f64>) -> PyResult<Bound<'py, PyAny>> {
        let m = match &mut self.dynamics {
            Dynamics::Two(d) => {
                let q = fixed2("q", &q)?;
                guard(|| d.mass_matrix(q, &theta).map_err(to_py))?
            }
            Dynamics::Serial(d) => guard(|| d.mass_matrix(&q, &theta).map_err(to_py))?,
        };
        let d = m.nrows();
        // nalgebra is column-major; the matrix is symmetric, but transpose for the row-major copy
        array(py, &[], &[d, d], m.transpose().as_slice().to_vec())
    }

    /// The bias forces C(x, xd) xd + G(x) (m+n): the equations of motion at zero acceleration,
    /// what MuJoCo calls `qfrc_bias`.
    fn bias<'py>(
        &mut self,
        py: Python<'py>,
        q: Vec<f64>,
        qd: Vec<f64>,
        theta: Vec<f64>,
        theta_dot: Vec<f64>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let b = match &mut self.dynamics {
            Dynamics::Two(d) => {
                let (q, qd) = (fixed2("q", &q)?, fixed2("qd", &qd)?);
                guard(|| d.bias(q, qd, &theta, &theta_dot).map_err(to_py))?
            }
            Dynamics::Serial(d) => guard(|| d.bias(&q, &qd, &theta, &theta_dot).map_err(to_py))?,
        };
        array(py, &[], &[b.len()], b.as_slice().to_vec())
    }

    /// The joint torques (N m for R joints, N for P joints) giving the base acceleration `a` =
    /// (ax, ay) = (xdd0, ydd0 + g0) at joints (q, qd) with the chain at (theta, theta_dot); a
    /// serial base's joint accelerations follow its redundancy rule (the held end-link angle
    /// `robot.base.phi` under "orientation").
    fn torques(
        &mut self,
        q: Vec<f64>,
        qd: Vec<f64>,
        theta: Vec<f64>,
        theta_dot: Vec<f64>,
        a: Vec<f64>,
    ) -> PyResult<Vec<f64>> {
        let a = fixed2("a", &a)?;
        match &mut self.dynamics {
            Dynamics::Two(d) => {
                let (q, qd) = (fixed2("q", &q)?, fixed2("qd", &qd)?);
                guard(|| d.torques(q, qd, &theta, &theta_dot, a).map_err(to_py)).map(|t| t.to_vec())
            }
            Dynamics::Serial(d) => {
                let end = self.sc.base.serial().and_then(|s| s.phi).map(|phi| [phi, 0.0, 0.0]);
                guard(|| d.torques(&q, &qd, &theta, &theta_dot, a, end).map_err(to_py)).map(|(_, t)| t)
            }
        }
    }

    /// The MuJoCo model (MJCF text) of the robot, every passive hinge moved `hinge_offset` m
    /// along its link from the centre of percussion.
    #[pyo3(signature = (hinge_offset = 0.0))]
    fn mjcf(&self, hinge_offset: f64) -> PyResult<String> {
        if let Some(d) = self.serial_description(hinge_offset)? {
            return Ok(d.mjcf());
        }
        Ok(self.description(hinge_offset)?.mjcf())
    }

    /// The robot as URDF text (see `mjcf`).
    #[pyo3(signature = (hinge_offset = 0.0))]
    fn urdf(&self, hinge_offset: f64) -> PyResult<String> {
        if let Some(d) = self.serial_description(hinge_offset)? {
            return Ok(d.urdf());
        }
        Ok(self.description(hinge_offset)?.urdf())
    }
}

impl WholeRobot {
    /// A serial base's description (its links' masses, or for a massless arm stand-in bodies),
    /// or None on a two-joint base.
    fn serial_description(&self, hinge_offset: f64) -> PyResult<Option<SerialDescription<'_>>> {
        let Some(s) = self.sc.base.serial() else {
            return Ok(None);
        };
        if !hinge_offset.is_finite() {
            return Err(input(format!("hinge_offset must be finite, got {hinge_offset}")));
        }
        Ok(Some(SerialDescription {
            name: &self.sc.name,
            robot: &self.sc.robot,
            base: &s.base,
            arm: s.inertia.as_ref(),
            torque_limits: None,
            hinge_offset,
        }))
    }

    fn description(&self, hinge_offset: f64) -> PyResult<Description<'_>> {
        let arm = self.arm.as_ref().ok_or_else(|| {
            input("the exported robot needs the arm's masses: give robot.base.joint1.mass and robot.base.joint2.mass (with com and inertia for a revolute joint)")
        })?;
        if !hinge_offset.is_finite() {
            return Err(input(format!("hinge_offset must be finite, got {hinge_offset}")));
        }
        Ok(Description {
            name: &self.sc.name,
            robot: &self.sc.robot,
            base: self.sc.base.two("WholeRobot").map_err(to_py)?,
            arm,
            joint_limits: self.sc.joint_limits,
            torque_limits: None,
            hinge_offset,
        })
    }
}
