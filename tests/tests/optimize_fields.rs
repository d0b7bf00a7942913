//! Bad `[plan.optimize]` input: each mistake gets an error that names the field and says what is
//! valid (an unknown cost, a bad weight, extra out of range, no cost, an unknown key, a bad
//! tolerance), and a set of limits no plan of the family can meet names the limit.

use runtime::app::resolve;
use runtime::app::Scenario;
use runtime::plan::MAX_EXTRA;
use runtime::InputError;
use runtime::PlanError;
use runtime::XynrError;

const OPTIMISED: &str = include_str!("../../scenarios/gravity-optimised.toml");

/// The scenario with its `[plan.optimize]` section replaced by `section` (the lines after the
/// header).
fn with_section(section: &str) -> String {
    let start = OPTIMISED.find("[plan.optimize]").unwrap();
    let end = OPTIMISED.find("[track]").unwrap();
    format!(
        "{}[plan.optimize]\n{section}\n\n{}",
        &OPTIMISED[..start],
        &OPTIMISED[end..]
    )
}

/// The field and message of the error that parsing `section` gives.
fn parse_error(section: &str) -> (String, String) {
    match Scenario::parse("s.toml", &with_section(section)) {
        Err(XynrError::Input(InputError::InvalidParameter { field, message })) => (field, message),
        Err(e) => panic!("{section}: expected a field error, got {e}"),
        Ok(_) => panic!("{section}: accepted"),
    }
}

#[test]
fn the_shipped_section_parses() {
    let sc = Scenario::parse("s.toml", OPTIMISED).unwrap();
    let o = sc.optimize.unwrap();
    assert_eq!((o.extra, o.cost.accel, o.cost.force, o.cost.swing), (4, 1.0, 0.0, 0.0));
    let sc = Scenario::parse(
        "s.toml",
        &with_section("cost = { accel = 1.0, swing = 10 }\nextra = 2\ntolerance = 1e-8\nmax_evaluations = 50"),
    )
    .unwrap();
    let o = sc.optimize.unwrap();
    assert_eq!(
        (o.cost.accel, o.cost.swing, o.extra, o.ftol, o.max_evals),
        (1.0, 10.0, 2, 1e-8, 50)
    );
}

#[test]
fn an_unknown_cost_name_lists_the_costs() {
    let (field, msg) = parse_error("cost = \"jerk\"\nextra = 4");
    assert_eq!(field, "plan.optimize.cost");
    for want in ["\"jerk\"", "\"accel\"", "\"force\"", "\"swing\"", "table"] {
        assert!(msg.contains(want), "{msg}");
    }
    let (field, msg) = parse_error("cost = { jerk = 1.0 }");
    assert_eq!(field, "plan.optimize.cost.jerk");
    assert!(msg.contains("accel, force, swing"), "{msg}");
    let (field, _) = parse_error("cost = 3");
    assert_eq!(field, "plan.optimize.cost");
}

#[test]
fn a_negative_or_non_finite_weight_is_refused() {
    for (weights, key) in [
        ("{ accel = 1.0, swing = -10.0 }", "swing"),
        ("{ force = nan }", "force"),
        ("{ accel = inf }", "accel"),
        ("{ accel = \"much\" }", "accel"),
    ] {
        let (field, msg) = parse_error(&format!("cost = {weights}"));
        assert_eq!(field, format!("plan.optimize.cost.{key}"), "{weights}");
        assert!(msg.contains("finite, non-negative weight"), "{msg}");
    }
    let (field, msg) = parse_error("cost = { accel = 0.0 }");
    assert_eq!(field, "plan.optimize.cost");
    assert!(msg.contains("no positive weight"), "{msg}");
}

#[test]
fn extra_out_of_range_names_the_range() {
    for extra in [
        "-1".to_string(),
        (MAX_EXTRA + 1).to_string(),
        "2.5".to_string(),
        "\"four\"".to_string(),
    ] {
        let (field, msg) = parse_error(&format!("cost = \"accel\"\nextra = {extra}"));
        assert_eq!(field, "plan.optimize.extra", "{extra}");
        assert!(
            msg.contains(&format!("from 0 (the minimal plan, not optimised) to {MAX_EXTRA}")),
            "{msg}"
        );
    }
    // the bounds themselves are valid; 0 is the minimal plan, resolved unchanged
    let top = Scenario::parse(
        "s.toml",
        &with_section(&format!("cost = \"accel\"\nextra = {MAX_EXTRA}")),
    )
    .unwrap();
    assert_eq!(top.optimize.unwrap().extra, MAX_EXTRA);
    let zero = Scenario::parse("s.toml", &with_section("cost = \"accel\"\nextra = 0")).unwrap();
    assert!(!zero.optimizes() && resolve(&zero).unwrap().optimization.is_none());
}

#[test]
fn a_section_without_cost_says_what_to_give() {
    let (field, msg) = parse_error("extra = 4");
    assert_eq!(field, "plan.optimize.cost");
    assert!(msg.contains("missing") && msg.contains("\"accel\""), "{msg}");
}

#[test]
fn unknown_keys_and_bad_solver_settings_are_named() {
    let (field, msg) = parse_error("cost = \"accel\"\nextras = 4");
    assert_eq!(field, "plan.optimize.extras");
    assert!(msg.contains("cost, extra, tolerance, max_evaluations"), "{msg}");
    for tol in ["0.0", "-1e-8", "0.5", "nan"] {
        let (field, msg) = parse_error(&format!("cost = \"accel\"\ntolerance = {tol}"));
        assert_eq!(field, "plan.optimize.tolerance", "{tol}");
        assert!(msg.contains("between 1e-16 and 1e-2"), "{msg}");
    }
    let (field, _) = parse_error("cost = \"accel\"\nmax_evaluations = 0");
    assert_eq!(field, "plan.optimize.max_evaluations");
}

/// At rest with links up the base accelerates at |a| = g0 = 9.81 whatever the free coefficients
/// are (they keep every boundary condition), so accel = 9 cannot be met: the error names that
/// limit, not only the section, and it is a plan error (the limits cannot be met), not bad input.
#[test]
fn infeasible_limits_name_the_limit_that_cannot_be_met() {
    let text = OPTIMISED.replace("[plan.optimize]", "[plan.limits]\naccel = 9.0\n\n[plan.optimize]");
    let sc = Scenario::parse("s.toml", &text).unwrap();
    let e = resolve(&sc).unwrap_err();
    assert!(
        matches!(&e, XynrError::Plan(PlanError::Infeasible { field, .. }) if field == "plan.limits.accel"),
        "{e:?}"
    );
    let err = e.to_string();
    assert!(err.starts_with("plan.limits.accel: "), "{err}");
    assert!(err.contains("cannot be met") && err.contains("relax"), "{err}");
}
