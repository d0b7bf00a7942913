//! The progress line on stderr while a plan optimisation runs: evaluations, the cost reached
//! relative to the minimal plan, the duration being tried (shortest-duration search) and the
//! time so far (of the whole search, when it is one).
//!
//! A solve that finishes within [`QUIET_FOR`] prints nothing (most n = 2 solves take well under
//! a second, and a line that flashes for a frame only clutters the output); after that the line
//! appears and is redrawn at most every [`REDRAW_EVERY`], so formatting it costs the solver
//! nothing measurable. Like the run bar, it is hidden when stderr is not a terminal.

use crate::plan::optimize::Progress;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::time::{Duration, Instant};

/// How long a solve runs before its line appears.
const QUIET_FOR: Duration = Duration::from_millis(300);
/// The shortest interval between two redraws of the message.
const REDRAW_EVERY: Duration = Duration::from_millis(50);

/// The text of the line for `s` (what [`SolveLine`] shows).
pub(crate) fn message(label: &str, s: &Progress) -> String {
    let at = match s.duration {
        Some(t) => format!(" at T = {t:.4} s"),
        None => String::new(),
    };
    let ratio = if s.ratio.is_finite() {
        format!("cost {:.4} of the minimal plan's", s.ratio)
    } else {
        "no feasible cost yet".to_string()
    };
    format!(
        "optimising {label}{at}: {} evaluations, {ratio}, {:.1} s",
        s.evaluations,
        s.elapsed.as_secs_f64()
    )
}

/// A spinner line on stderr for one optimisation (or one shortest-duration search).
pub(crate) struct SolveLine {
    label: String,
    bar: Option<ProgressBar>,
    target: Option<ProgressDrawTarget>,
    last: Option<Instant>,
    /// When the line was made: a shortest-duration search is many solves, each reporting its
    /// own elapsed time, and the line shows (and waits [`QUIET_FOR`] on) the whole search's.
    created: Instant,
}

impl SolveLine {
    /// A line for the scenario `label`, drawn on stderr.
    pub(crate) fn new(label: &str) -> SolveLine {
        SolveLine::with_target(label, ProgressDrawTarget::stderr())
    }

    /// The same, drawn on `target` (tests draw into a recording terminal).
    fn with_target(label: &str, target: ProgressDrawTarget) -> SolveLine {
        SolveLine {
            label: label.to_string(),
            bar: None,
            target: Some(target),
            last: None,
            created: Instant::now(),
        }
    }

    /// Takes the optimiser's report; shows or redraws the line when it is due.
    pub(crate) fn update(&mut self, s: &Progress) {
        let s = &Progress {
            elapsed: s.elapsed.max(self.created.elapsed()),
            ..*s
        };
        if s.elapsed < QUIET_FOR {
            return;
        }
        let now = Instant::now();
        if self.last.is_some_and(|t| now.duration_since(t) < REDRAW_EVERY) {
            return;
        }
        self.last = Some(now);
        let bar = self.bar.get_or_insert_with(|| {
            let target = self.target.take().unwrap_or_else(ProgressDrawTarget::stderr);
            let pb = ProgressBar::with_draw_target(None, target);
            pb.set_style(ProgressStyle::with_template("{spinner} {msg}").expect("valid template"));
            pb
        });
        bar.set_message(message(&self.label, s));
        bar.tick();
    }

    /// Whether the line has been shown.
    #[cfg(test)]
    fn shown(&self) -> bool {
        self.bar.is_some()
    }

    /// Removes the line (the caller prints the solve's result in its place).
    pub(crate) fn finish(mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

impl Drop for SolveLine {
    fn drop(&mut self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use indicatif::TermLike;
    use std::sync::{Arc, Mutex};

    /// A terminal that records what is written to it.
    #[derive(Debug, Clone, Default)]
    struct Recorder(Arc<Mutex<String>>);

    impl TermLike for Recorder {
        fn width(&self) -> u16 {
            200
        }
        fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn write_line(&self, s: &str) -> std::io::Result<()> {
            let mut t = self.0.lock().unwrap();
            t.push_str(s);
            t.push('\n');
            Ok(())
        }
        fn write_str(&self, s: &str) -> std::io::Result<()> {
            self.0.lock().unwrap().push_str(s);
            Ok(())
        }
        fn clear_line(&self) -> std::io::Result<()> {
            Ok(())
        }
        fn flush(&self) -> std::io::Result<()> {
            Ok(())
        }
    }

    fn state(evaluations: usize, ms: u64, duration: Option<f64>) -> Progress {
        Progress {
            evaluations,
            ratio: 0.5123,
            elapsed: Duration::from_millis(ms),
            duration,
        }
    }

    #[test]
    fn a_short_solve_prints_nothing() {
        let rec = Recorder::default();
        let mut line = SolveLine::with_target("quick", ProgressDrawTarget::term_like(Box::new(rec.clone())));
        for k in 0..50 {
            line.update(&state(k, k as u64 * 5, None));
        }
        assert!(!line.shown());
        line.finish();
        assert_eq!(rec.0.lock().unwrap().as_str(), "");
    }

    #[test]
    fn a_long_solve_shows_where_it_is() {
        let rec = Recorder::default();
        let mut line = SolveLine::with_target("slow", ProgressDrawTarget::term_like(Box::new(rec.clone())));
        line.update(&state(10, 100, None));
        assert!(!line.shown());
        line.update(&state(420, 1500, Some(3.25)));
        assert!(line.shown());
        let text = rec.0.lock().unwrap().clone();
        assert!(
            text.contains("optimising slow at T = 3.2500 s: 420 evaluations, cost 0.5123 of the minimal plan's, 1.5 s"),
            "{text:?}"
        );
        line.finish();
    }

    #[test]
    fn an_infeasible_start_is_named() {
        let s = Progress {
            ratio: f64::INFINITY,
            ..state(3, 400, None)
        };
        assert_eq!(
            message("x", &s),
            "optimising x: 3 evaluations, no feasible cost yet, 0.4 s"
        );
    }
}
