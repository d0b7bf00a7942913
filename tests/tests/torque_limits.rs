//! `[plan.limits] torque`: the continuous check reads the whole robot's joint torques (the CSV's
//! `tau1_ref, tau2_ref`), the torque-limited shortest plan meets its bounds on a dense scan while
//! 0.98 T* does not, a bound below the static load at a boundary at rest is refused before any
//! search (checked against the load written here from the robot's potential energy), and bad
//! bounds name their field.

use runtime::app::{resolve, Scenario};
use runtime::model::{ArmDynamics, BaseKind, ChainPlant};
use runtime::plan::{plan_and_check, LimitCheck, Plan, Quantity};
use runtime::{FlatOutput, Generic, PlanError, XynrError};

const SHORTEST: &str = include_str!("../../scenarios/arm-torque-shortest.toml");

fn parse(text: &str) -> runtime::Result<Scenario> {
    Scenario::parse("arm-torque-shortest.toml", text)
}

/// The nominal joint torques at t, as the CSV's tau1_ref, tau2_ref are computed.
fn torques(sc: &Scenario, plan: &Plan, maps: &mut Generic, t: f64) -> [f64; 2] {
    let mut dynamics =
        ArmDynamics::new(*sc.base.two("test").unwrap(), sc.arm, ChainPlant::from_robot(&sc.robot)).unwrap();
    let mut out = FlatOutput::new(sc.n());
    plan.reference_at(maps, t, &mut out).unwrap();
    dynamics.torques_at(&out.q, &out.qd, out.a, None).unwrap().1
}

/// The check's torque channels are |τ1|, |τ2| of the CSV's nominal torques, with the arm's
/// masses and, when they are left out, of the massless arm (τ = Jᵀ F).
#[test]
fn the_torque_channels_read_the_whole_robots_torques() {
    let massless = SHORTEST
        .lines()
        .filter(|l| !l.starts_with("joint"))
        .collect::<Vec<_>>()
        .join("\n");
    for text in [SHORTEST.to_string(), massless] {
        let sc = parse(&text).unwrap();
        let mut maps = Generic::new(&sc.robot).unwrap();
        let plan = Plan::new(&mut maps, &sc.start, &sc.goal, 4.0).unwrap();
        let mut check = LimitCheck::new(&sc.robot, sc.base.two("test").unwrap(), &sc.plan_limits).unwrap();
        let channels: Vec<Quantity> = check.channels().iter().map(|c| c.quantity).collect();
        assert_eq!(channels, [Quantity::Torque(0), Quantity::Torque(1)]);
        assert_eq!(
            channels.iter().map(|q| q.to_string()).collect::<Vec<_>>(),
            ["|tau1|", "|tau2|"]
        );
        for i in 0..=40 {
            let t = 4.0 * i as f64 / 40.0;
            let (_, values) = check.usage_at_time(&plan, &mut maps, t).unwrap();
            let tau = torques(&sc, &plan, &mut maps, t);
            assert_eq!(values, [tau[0].abs(), tau[1].abs()], "t = {t}, arm {:?}", sc.arm);
        }
    }
}

/// The shortest plan under the torque bounds meets them along a dense scan of its own, with
/// joint 1's bound active; 0.98 T* violates a torque bound.
#[test]
fn the_torque_limited_shortest_plan_meets_its_bounds_and_098_fails() {
    let sc = parse(SHORTEST).unwrap();
    let r = resolve(&sc).unwrap();
    let s = r.shortest.as_ref().unwrap();
    assert_eq!(s.usage[0].channel.quantity, Quantity::Torque(0));
    assert!(s.usage[0].usage > 0.999 && s.usage[0].usage <= 1.0, "{:?}", s.usage[0]);
    let mut maps = Generic::new(&sc.robot).unwrap();
    let bounds = sc.plan_limits.torque.unwrap().max;
    let mut peak = [0.0f64; 2];
    let samples = 20_000;
    for i in 0..=samples {
        let tau = torques(&sc, &r.plan, &mut maps, r.duration() * i as f64 / samples as f64);
        for k in 0..2 {
            peak[k] = peak[k].max(tau[k].abs());
        }
    }
    eprintln!("T* = {} s, peak |tau| = {peak:?} against {bounds:?}", r.duration());
    for k in 0..2 {
        assert!(peak[k] <= bounds[k], "joint {}: {} > {}", k + 1, peak[k], bounds[k]);
    }
    assert!(
        peak[0] > 0.999 * bounds[0],
        "joint 1's bound should be the active one: {peak:?}"
    );
    let mut check = LimitCheck::new(&sc.robot, sc.base.two("test").unwrap(), &sc.plan_limits).unwrap();
    let faster = 0.98 * r.duration();
    match plan_and_check(&mut maps, &mut check, &sc.start, &sc.goal, faster, &sc.vias) {
        Err(XynrError::Plan(PlanError::LimitViolated {
            limit,
            quantity,
            value,
            bound,
            ..
        })) => {
            assert_eq!((limit, quantity.as_str()), ("torque", "|tau1|"));
            assert!(value > bound);
        }
        other => panic!("0.98 T* = {faster} s should exceed a torque bound: {other:?}"),
    }
}

/// The static load of an RR arm holding its base point with the chain hanging still, written
/// from the potential energy V(q) = g0 (m1 y_c1 + m2 y_c2 + M y_p) (link centres of mass, chain
/// mass M at the base point p): τ = ∂V/∂q by central differences.
fn rr_static_load(sc: &Scenario, q: [f64; 2]) -> [f64; 2] {
    let BaseKind::RR { a1, a2, .. } = sc.base.two("test").unwrap().kind() else {
        panic!("an RR base")
    };
    let (m1, c1, m2, c2) = (20.0, 1.75, 10.0, 1.25);
    let chain: f64 = sc.robot.links().iter().map(|l| l.mass).sum();
    let g0 = sc.robot.g0();
    let v = |q: [f64; 2]| {
        let (s1, s12) = (q[0].sin(), (q[0] + q[1]).sin());
        g0 * (m1 * c1 * s1 + m2 * (a1 * s1 + c2 * s12) + chain * (a1 * s1 + a2 * s12))
    };
    let h = 1e-6;
    [0, 1].map(|k| {
        let (mut up, mut down) = (q, q);
        up[k] += h;
        down[k] -= h;
        (v(up) - v(down)) / (2.0 * h)
    })
}

/// A bound below the load the arm holds at the start is refused while the scenario is read,
/// naming the field, the joint and the torque needed; a bound just above it is accepted. A slow
/// plan's torques at its start tend to that load.
#[test]
fn a_bound_below_the_static_load_is_refused_before_any_search() {
    let sc = parse(SHORTEST).unwrap();
    let q = sc
        .base
        .two("test")
        .unwrap()
        .inverse([sc.start[0], sc.start[1]])
        .unwrap();
    let load = rr_static_load(&sc, q);
    eprintln!("static load at the start: {load:?}");
    assert!((load[0] - 577.476143).abs() < 1e-5, "{load:?}");
    let theta = &sc.start[2..2 + sc.n()];
    let held = ArmDynamics::new(*sc.base.two("test").unwrap(), sc.arm, ChainPlant::from_robot(&sc.robot))
        .unwrap()
        .static_torques(q, theta)
        .unwrap();
    for k in 0..2 {
        approx::assert_relative_eq!(held[k], load[k], max_relative = 1e-9);
    }
    // a rest-to-rest plan's base acceleration jumps at its ends (the derivative of order 2n + 2
    // is free there), so its torque at t = 0 is the load only in the slow limit
    let mut maps = Generic::new(&sc.robot).unwrap();
    for (duration, tol) in [(40.0, 1e-6), (400.0, 1e-9)] {
        let plan = Plan::new(&mut maps, &sc.start, &sc.goal, duration).unwrap();
        let at_start = torques(&sc, &plan, &mut maps, 0.0);
        eprintln!("T = {duration} s: tau(0) = {at_start:?}");
        for k in 0..2 {
            approx::assert_relative_eq!(at_start[k], load[k], max_relative = tol);
        }
    }
    let low = SHORTEST.replace("torque = [1000.0, 300.0]", "torque = [577.0, 300.0]");
    let msg = parse(&low).unwrap_err().to_string();
    assert!(msg.starts_with("plan.limits.torque[0]: joint 1 needs "), "{msg}");
    let needed: f64 = msg["plan.limits.torque[0]: joint 1 needs ".len()..]
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((needed - load[0].abs()).abs() < 1e-6, "{needed} against {}", load[0]);
    assert!(msg.contains("to hold plan.start at rest"), "{msg}");
    // the goal's load is larger: a bound between the two is refused at the goal
    let goal = rr_static_load(
        &sc,
        sc.base.two("test").unwrap().inverse([sc.goal[0], sc.goal[1]]).unwrap(),
    );
    assert!(goal[0] > load[0]);
    let between = format!("torque = [{}, 300.0]", 0.5 * (load[0] + goal[0]));
    let msg = parse(&SHORTEST.replace("torque = [1000.0, 300.0]", &between))
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with(&format!(
            "plan.limits.torque[0]: joint 1 needs {:.6} N m to hold plan.goal",
            goal[0]
        )),
        "{msg}"
    );
    let just_above = format!("torque = [{}, 300.0]", goal[0] * (1.0 + 1e-6));
    parse(&SHORTEST.replace("torque = [1000.0, 300.0]", &just_above)).unwrap();
    // a PP gantry without masses: joint 2 carries the chain's weight, in N
    let pp = SHORTEST
        .lines()
        .filter(|l| !l.starts_with("joint") && !l.starts_with("links") && !l.starts_with("elbow"))
        .collect::<Vec<_>>()
        .join("\n")
        .replace("kind = \"RR\"", "kind = \"PP\"")
        .replace("torque = [1000.0, 300.0]", "torque = [1.0, 1.0]");
    let msg = parse(&pp).unwrap_err().to_string();
    let weight = 9.81
        * parse(SHORTEST)
            .unwrap()
            .robot
            .links()
            .iter()
            .map(|l| l.mass)
            .sum::<f64>();
    assert!(
        msg.starts_with(&format!(
            "plan.limits.torque[1]: joint 2 needs {weight:.6} N to hold plan.start"
        )),
        "{msg}"
    );
    assert!(msg.contains("the arm is massless"), "{msg}");
}

#[test]
fn bad_torque_limits_name_the_field_and_say_what_is_valid() {
    for (bounds, field, says) in [
        (
            "[1000.0]",
            "plan.limits.torque:",
            "give two bounds [tau1_max, tau2_max]",
        ),
        ("[1000.0, 300.0, 1.0]", "plan.limits.torque:", "got 3 values"),
        ("[0.0, 300.0]", "plan.limits.torque[0]:", "must be positive"),
        ("[1000.0, -3.0]", "plan.limits.torque[1]:", "must be positive"),
        ("[nan, 300.0]", "plan.limits.torque[0]:", "must be a finite number"),
        ("[1000.0, inf]", "plan.limits.torque[1]:", "must be a finite number"),
    ] {
        let text = SHORTEST.replace("[1000.0, 300.0]", bounds);
        let msg = parse(&text).unwrap_err().to_string();
        assert!(msg.starts_with(field) && msg.contains(says), "{bounds}: {msg}");
    }
}
