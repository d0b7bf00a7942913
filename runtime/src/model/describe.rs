//! The whole robot (arm with its inertia, passive chain, gravity) written as a MuJoCo MJCF model
//! and as URDF, the description other simulators and ROS tools load.
//!
//! Both files put the plane of motion in the world's x–z plane with z up (the simulators'
//! convention): a point (x, y) of the plane is (x, 0, y), gravity g0 points along −z, and every
//! hinge turns about −y, so a positive angle turns x towards z as it turns x towards y in the
//! plane. Each body's frame has its x axis along its link: an R link's centre of mass is at
//! (c, 0, 0) and the next joint at (link length, 0, 0); passive link i's centre of mass is at
//! (d_i, 0, 0) and joint i+1 at (l_i, 0, 0), the centre of percussion (moved by `hinge_offset`
//! along the link when given, to model a hinge that is not exactly there).
//!
//! The joints are in tree order q1, q2, then one hinge per passive link. A hinge's angle in
//! these files is relative to its parent body, as every tree description has it: with
//! s = q1 + q2 (RR), q1 (RP), q2 (PR) or 0 (PP) the orientation of the body the chain hangs
//! from, the file's passive angles are φ_1 = θ_1 − s and φ_i = θ_i − θ_{i−1}.
//!
//! Rotations happen only about the hinge axis, so only the inertia about y enters the motion.
//! The other two principal inertias are written as what the simulators require of a body
//! (positive, and obeying the triangle inequality): (ε, I, I + ε) with ε = [`SPARE_INERTIA`].
//! A point mass (a P joint's carriage) gets I = [`POINT_INERTIA`], since MuJoCo refuses a zero
//! one; only RP's slider turns (with q1), adding that much to the arm's M11.

use crate::model::arm::{ArmInertia, ArmLink};
use crate::model::base::{Base, BaseKind};
use crate::model::robot::Robot;
use std::fmt::Write as _;

/// The principal inertias about the two axes the planar motion never turns about (kg m²).
pub const SPARE_INERTIA: f64 = 1e-6;
/// The inertia about the hinge axis written for a point mass (kg m²): MuJoCo needs every
/// principal inertia above 1e-15.
pub const POINT_INERTIA: f64 = 1e-12;

/// What the description is made of.
#[derive(Debug, Clone, Copy)]
pub struct Description<'a> {
    pub name: &'a str,
    pub robot: &'a Robot,
    pub base: &'a Base,
    pub arm: &'a ArmInertia,
    /// `[robot.base] limits`: the joints' ranges, when given (rad for R, m for P).
    pub joint_limits: Option<[[f64; 2]; 2]>,
    /// Motor limits (N m for R, N for P), when given.
    pub torque_limits: Option<[f64; 2]>,
    /// Added to every passive joint spacing l_1..l_{n−1} (m): 0 hinges each link at its
    /// predecessor's centre of percussion.
    pub hinge_offset: f64,
}

/// One body of the tree: name, its joint, where it sits in its parent's frame, and its inertia.
pub(crate) struct Node {
    pub(crate) name: String,
    pub(crate) joint: String,
    /// Revolute (about −y) or prismatic along the plane direction (dx, dy) in the parent's frame.
    pub(crate) slide: Option<[f64; 2]>,
    /// Position in the parent's frame (plane coordinates).
    pub(crate) pos: [f64; 2],
    pub(crate) mass: f64,
    /// Centre of mass in the body's frame (plane coordinates; on the x axis for a link).
    pub(crate) com: [f64; 2],
    /// Inertia about the hinge axis at the centre of mass.
    pub(crate) inertia: f64,
    /// Length drawn for the body (its link), 0 for none.
    pub(crate) length: f64,
    pub(crate) limit: Option<[f64; 2]>,
    pub(crate) torque: Option<f64>,
}

/// Writes a number in its shortest round-trip form (exact in both formats' parsers).
fn num(v: f64) -> String {
    format!("{v:?}")
}

/// A plane point (x, y) as world "x 0 y".
fn xyz(p: [f64; 2]) -> String {
    format!("{} 0 {}", num(p[0]), num(p[1]))
}

impl Description<'_> {
    /// The tree from the base to the last passive link.
    fn nodes(&self) -> Vec<Node> {
        let links = self.arm.links();
        let mci = |j: usize| match links[j] {
            ArmLink::Revolute { mass, com, inertia } => (mass, com, inertia),
            ArmLink::Prismatic { mass } => (mass, 0.0, POINT_INERTIA),
        };
        let ((m1, c1, i1), (m2, c2, i2)) = (mci(0), mci(1));
        let lim = |j: usize| self.joint_limits.map(|l| l[j]);
        let tq = |j: usize| self.torque_limits.map(|t| t[j]);
        let node = |j: usize, slide, pos, (mass, com, inertia): (f64, f64, f64), length| Node {
            name: format!("arm{}", j + 1),
            joint: format!("q{}", j + 1),
            slide,
            pos,
            mass,
            com: [com, 0.0],
            inertia,
            length,
            limit: lim(j),
            torque: tq(j),
        };
        let o = self.base.origin();
        // (first arm body, second arm body, where the chain hangs in the second's frame)
        let (a, b, attach) = match self.base.kind() {
            BaseKind::RR { a1, a2, .. } => (
                node(0, None, o, (m1, c1, i1), a1),
                node(1, None, [a1, 0.0], (m2, c2, i2), a2),
                [a2, 0.0],
            ),
            BaseKind::RP => (
                node(0, None, o, (m1, c1, i1), 0.0),
                node(1, Some([1.0, 0.0]), [0.0, 0.0], (m2, c2, i2), 0.0),
                [0.0, 0.0],
            ),
            BaseKind::PR { a, .. } => (
                node(0, Some([1.0, 0.0]), o, (m1, c1, i1), 0.0),
                node(1, None, [0.0, 0.0], (m2, c2, i2), a),
                [a, 0.0],
            ),
            BaseKind::PP => (
                node(0, Some([1.0, 0.0]), o, (m1, c1, i1), 0.0),
                node(1, Some([0.0, 1.0]), [0.0, 0.0], (m2, c2, i2), 0.0),
                [0.0, 0.0],
            ),
        };
        let mut out = vec![a, b];
        out.extend(chain_nodes(self.robot, self.hinge_offset, attach));
        out
    }

    /// The MuJoCo model: bodies nested in tree order, motors at q1 and q2, gravity, no
    /// contacts (the geoms are only drawn), and a 1 ms RK4 step.
    pub fn mjcf(&self) -> String {
        write_mjcf(self.name, self.robot.g0(), &self.nodes(), 2)
    }

    /// The same tree as URDF: one link per body, joints `q1`, `q2` (revolute, or continuous
    /// without limits; prismatic) and passive `continuous` joints `theta1..n`. URDF has no
    /// gravity field: the simulators' default −z is the plane's −y, of magnitude 9.81; a tilted
    /// plane's g0 is stated in a comment.
    pub fn urdf(&self) -> String {
        write_urdf(self.name, self.robot.g0(), &self.nodes())
    }
}

/// The passive chain's bodies `link1..n`, link 1 hinged at `attach` in the last arm body's frame
/// and each next link at its predecessor's spacing (plus `hinge_offset`, except after the last).
pub(crate) fn chain_nodes(robot: &Robot, hinge_offset: f64, attach: [f64; 2]) -> Vec<Node> {
    let n = robot.n();
    let l = robot.l();
    let mut pos = attach;
    let mut out = Vec::with_capacity(n);
    for (i, link) in robot.links().iter().enumerate() {
        let spacing = if i + 1 < n { l[i] + hinge_offset } else { l[i] };
        out.push(Node {
            name: format!("link{}", i + 1),
            joint: format!("theta{}", i + 1),
            slide: None,
            pos,
            mass: link.mass,
            com: [link.com, 0.0],
            inertia: link.inertia,
            length: spacing,
            limit: None,
            torque: None,
        });
        pos = [spacing, 0.0];
    }
    out
}

/// The MuJoCo model of a tree of `nodes` (the first `actuated` with motors): bodies nested in
/// tree order, gravity g0 along −z, no contacts (the geoms are only drawn), and a 1 ms RK4 step.
pub(crate) fn write_mjcf(name: &str, g0: f64, nodes: &[Node], actuated: usize) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<!-- {}: the whole robot exported by xynr (arm, passive chain, gravity in the x-z plane) -->",
        name
    );
    let _ = writeln!(s, "<mujoco model=\"{}\">", name);
    let _ = writeln!(
        s,
        "  <compiler angle=\"radian\" inertiafromgeom=\"false\" autolimits=\"true\"/>"
    );
    let _ = writeln!(
            s,
            "  <option gravity=\"0 0 {}\" timestep=\"0.001\" integrator=\"RK4\">\n    <flag contact=\"disable\"/>\n  </option>",
            num(-g0)
        );
    let _ = writeln!(s, "  <worldbody>");
    let mut indent = String::from("    ");
    for node in nodes {
        let _ = writeln!(s, "{indent}<body name=\"{}\" pos=\"{}\">", node.name, xyz(node.pos));
        let ind = format!("{indent}  ");
        let range = node
            .limit
            .map_or(String::new(), |[lo, hi]| format!(" range=\"{} {}\"", num(lo), num(hi)));
        match node.slide {
            None => {
                let _ = writeln!(
                    s,
                    "{ind}<joint name=\"{}\" type=\"hinge\" axis=\"0 -1 0\"{range}/>",
                    node.joint
                );
            }
            Some(d) => {
                let _ = writeln!(
                    s,
                    "{ind}<joint name=\"{}\" type=\"slide\" axis=\"{}\"{range}/>",
                    node.joint,
                    xyz(d)
                );
            }
        }
        let _ = writeln!(
            s,
            "{ind}<inertial pos=\"{}\" mass=\"{}\" diaginertia=\"{} {} {}\"/>",
            xyz(node.com),
            num(node.mass),
            num(SPARE_INERTIA),
            num(node.inertia),
            num(node.inertia + SPARE_INERTIA)
        );
        if node.length > 0.0 {
            let _ = writeln!(
                s,
                "{ind}<geom type=\"capsule\" fromto=\"0 0 0 {}\" size=\"0.02\"/>",
                xyz([node.length, 0.0])
            );
        } else {
            let _ = writeln!(s, "{ind}<geom type=\"sphere\" size=\"0.04\"/>");
        }
        indent = ind;
    }
    for _ in nodes {
        indent.truncate(indent.len() - 2);
        let _ = writeln!(s, "{indent}</body>");
    }
    let _ = writeln!(s, "  </worldbody>");
    let _ = writeln!(s, "  <actuator>");
    for node in &nodes[..actuated] {
        let range = node
            .torque
            .map_or(String::new(), |t| format!(" ctrlrange=\"{} {}\"", num(-t), num(t)));
        let _ = writeln!(
            s,
            "    <motor name=\"tau{}\" joint=\"{}\" gear=\"1\"{range}/>",
            &node.joint[1..],
            node.joint
        );
    }
    let _ = writeln!(s, "  </actuator>");
    let _ = writeln!(s, "</mujoco>");
    s
}

/// The URDF of a tree of `nodes`: one link per body, actuated joints revolute (continuous
/// without limits) or prismatic, passive ones continuous; g0 stated in a comment (URDF has no
/// gravity field).
pub(crate) fn write_urdf(name: &str, g0: f64, nodes: &[Node]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<!-- {}: the whole robot exported by xynr; motion in the x-z plane, gravity g0 = {} m/s^2 along -z -->",
        name,
        num(g0)
    );
    let _ = writeln!(s, "<robot name=\"{}\">", name);
    let _ = writeln!(s, "  <link name=\"world\"/>");
    let mut parent = "world".to_string();
    for node in nodes {
        let _ = writeln!(s, "  <link name=\"{}\">", node.name);
        let _ = writeln!(s, "    <inertial>");
        let _ = writeln!(s, "      <origin xyz=\"{}\" rpy=\"0 0 0\"/>", xyz(node.com));
        let _ = writeln!(s, "      <mass value=\"{}\"/>", num(node.mass));
        let _ = writeln!(
            s,
            "      <inertia ixx=\"{}\" ixy=\"0\" ixz=\"0\" iyy=\"{}\" iyz=\"0\" izz=\"{}\"/>",
            num(SPARE_INERTIA),
            num(node.inertia),
            num(node.inertia + SPARE_INERTIA)
        );
        let _ = writeln!(s, "    </inertial>");
        let _ = writeln!(s, "  </link>");
        let (kind, axis) = match (node.slide, node.limit) {
            (Some(d), _) => ("prismatic", xyz(d)),
            (None, Some(_)) => ("revolute", "0 -1 0".to_string()),
            (None, None) => ("continuous", "0 -1 0".to_string()),
        };
        let _ = writeln!(s, "  <joint name=\"{}\" type=\"{kind}\">", node.joint);
        let _ = writeln!(s, "    <parent link=\"{parent}\"/>");
        let _ = writeln!(s, "    <child link=\"{}\"/>", node.name);
        let _ = writeln!(s, "    <origin xyz=\"{}\" rpy=\"0 0 0\"/>", xyz(node.pos));
        let _ = writeln!(s, "    <axis xyz=\"{axis}\"/>");
        // URDF's limit element carries the motor's effort limit too; 0 means none given
        let effort = node.torque.unwrap_or(0.0);
        match node.limit {
            Some([lo, hi]) => {
                let _ = writeln!(
                    s,
                    "    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"0\"/>",
                    num(lo),
                    num(hi),
                    num(effort)
                );
            }
            None if kind == "prismatic" || node.torque.is_some() => {
                let _ = writeln!(
                    s,
                    "    <limit lower=\"-1e9\" upper=\"1e9\" effort=\"{}\" velocity=\"0\"/>",
                    num(effort)
                );
            }
            None => {}
        }
        let _ = writeln!(s, "  </joint>");
        parent = node.name.clone();
    }
    let _ = writeln!(s, "</robot>");
    s
}
