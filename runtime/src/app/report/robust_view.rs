//! `DIR/NAME-robust/view.html`: a robustness sweep explorable in the browser, every trial
//! plotted per criterion against its perturbed value with its success and score, and its
//! parameters on hover. Self-contained like a run's page ([`super::view`]).

use super::json::{array, exact, string, Json};
use super::view::{page, VIEW_FILE};
use crate::app::command::staged::write_bytes;
use crate::app::robust::{Outcome, Score, Spec};
use anyhow::Result;
use std::path::Path;

/// The sweep's data as one JSON object: settings, scores and every trial.
fn data(name: &str, command: &str, outcomes: &[Outcome], scores: &[Score], spec: &Spec) -> String {
    let scores = array(scores.iter().map(|s| {
        Json::object()
            .field("criterion", string(s.criterion.name()))
            .field("label", string(s.criterion.value_label()))
            .field("score", exact(s.score))
            .field("values", s.values.to_string())
            .field("trials", s.trials.to_string())
            .done()
    }));
    let trials = array(outcomes.iter().map(|o| {
        let t = &o.trial;
        Json::object()
            .field("criterion", string(t.criterion.name()))
            .field("parameter", string(&t.parameter.to_string()))
            .field("value", exact(t.value))
            .field("repetition", t.repetition.to_string())
            .field("seed", t.seed.to_string())
            .field("success", o.success.to_string())
            .field("finalError", exact(o.final_error))
            .field("maxError", exact(o.max_error))
            .field("stop", string(o.stop_reason()))
            .done()
    }));
    Json::object()
        .field("name", string(name))
        .field("command", string(command))
        .field("threshold", exact(spec.threshold))
        .field("scores", scores)
        .field("trials", trials)
        .done()
}

/// Writes `dir/view.html` (`dir` the sweep's staged folder); returns its size in bytes.
pub(crate) fn write_robust_view(
    dir: &Path,
    name: &str,
    command: &str,
    outcomes: &[Outcome],
    scores: &[Score],
    spec: &Spec,
) -> Result<usize> {
    let block = format!(
        "<script type=\"application/json\" class=\"xynr-robust\">{}</script>",
        data(name, command, outcomes, scores, spec)
    );
    let html = page(&format!("{name}: robustness"), "robust", &block);
    write_bytes(&dir.join(VIEW_FILE), html.as_bytes())?;
    Ok(html.len())
}
