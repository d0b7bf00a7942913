//! The rounding-floor report of `xynr check`: the closed loop's rounding amplification with the
//! scenario's poles and with faster ones, and a warning when it leaves no room for the run's
//! self-check.

use crate::app::resolve::Resolved;
use crate::app::run::RESIDUAL_TOLERANCE;

/// Prints the report. A floor that cannot be computed (the error dynamics overflow, or a
/// perturbed state is singular) is reported as such: the plan itself was checked before.
pub fn print(resolved: &Resolved) {
    let (sc, plan, poles) = (&resolved.scenario, &resolved.plan, &resolved.tracking.poles);
    for line in &resolved.tracking.auto {
        println!("{line}");
    }
    // every probe runs before anything is printed, so the spinner of a long probe (large n)
    // never shares the terminal with the report
    let probe = super::late::Spinner::new("probing the rounding floor");
    // one set of sensitivities, resolve's, serves the four pole sets (and served "auto")
    let sens = resolved.tracking.sensitivity.get(&sc.robot, plan, poles);
    // the error is only shown, so each pole set gets its message rather than a copy of the error
    let floor = |poles: &[f64]| match sens {
        Ok(s) => s.ulp_amplification(&sc.robot, plan, poles).map_err(|e| e.to_string()),
        Err(e) => Err(e.to_string()),
    };
    let amp = floor(poles);
    let scaled: &[f64] = if amp.is_ok() { &[2.5, 5.0, 10.0] } else { &[] };
    let faster: Vec<String> = scaled
        .iter()
        .map(|f| {
            let poles: Vec<f64> = poles.iter().map(|p| p * f).collect();
            match floor(&poles) {
                Ok(a) => format!("x{f}: {:.3e} m", a.deviation),
                Err(_) => format!("x{f}: not computed (the error dynamics overflow)"),
            }
        })
        .collect();
    drop(probe);
    let amp = match amp {
        Ok(a) => a,
        Err(e) => {
            println!("rounding floor (track.poles): not computed: {e}");
            return;
        }
    };
    println!(
        "rounding floor (track.poles): one ulp of {} at t = {:.4} s moves CP_n by up to {:.3e} m in the exact closed loop",
        amp.component, amp.time, amp.deviation
    );
    println!("  with the poles scaled {}", faster.join(", "));
    if amp.deviation * 100.0 > RESIDUAL_TOLERANCE {
        println!(
            "  warning: above {:.0e} m; a run collects 10-100 times this, so it cannot be expected to meet its {:.0e} m self-check: use faster poles, with a sim.dt that resolves them, or track.poles = \"auto\", which chooses them (docs/defaults.md)",
            RESIDUAL_TOLERANCE / 100.0,
            RESIDUAL_TOLERANCE
        );
    }
}
