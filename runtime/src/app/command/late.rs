//! Progress for work that turns out to be long: a spinner over one stage of `check` or `run`
//! (planning, the rounding-floor probe) and a bar over a run's CSV rows, each drawn on stderr
//! only once its work has taken more than `DELAY`, so quick commands print nothing extra.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::{self, Write};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};

/// How long work runs before its progress appears.
const DELAY: Duration = Duration::from_secs(1);

/// A spinner with the stage's name and its elapsed time, shown after `DELAY`; cleared when
/// dropped. A watcher thread shows it, since the stage itself (a library call) reports nothing.
pub struct Spinner {
    bar: ProgressBar,
    done: Arc<AtomicBool>,
}

impl Spinner {
    /// Starts timing the stage `what` ("planning NAME").
    pub fn new(what: &str) -> Spinner {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::hidden());
        bar.set_style(ProgressStyle::with_template("{spinner} {msg} {elapsed}").expect("valid template"));
        bar.set_message(what.to_string());
        let done = Arc::new(AtomicBool::new(false));
        let (b, d) = (bar.clone(), done.clone());
        thread::spawn(move || {
            thread::sleep(DELAY);
            if !d.load(Ordering::Acquire) {
                b.set_draw_target(ProgressDrawTarget::stderr());
                b.enable_steady_tick(Duration::from_millis(200));
            }
        });
        Spinner { bar, done }
    }
}

impl Drop for Spinner {
    fn drop(&mut self) {
        self.done.store(true, Ordering::Release);
        self.bar.finish_and_clear();
    }
}

/// A writer around a run's CSV that counts the rows passing through it and, once the run has
/// taken more than `DELAY`, shows a bar of them against the rows the run will write.
pub struct RowBar<W: Write> {
    inner: W,
    bar: ProgressBar,
    rows: u64,
    start: Instant,
    shown: bool,
}

impl<W: Write> RowBar<W> {
    /// Wraps `inner` for the run `name`, which writes about `expected` rows.
    pub fn new(inner: W, name: &str, expected: u64) -> RowBar<W> {
        let bar = ProgressBar::with_draw_target(Some(expected.max(1)), ProgressDrawTarget::hidden());
        bar.set_style(
            ProgressStyle::with_template("{bar:30} {pos}/{len} rows {elapsed} (eta {eta}) {msg}")
                .expect("valid template"),
        );
        bar.set_message(format!("running {name}"));
        RowBar {
            inner,
            bar,
            rows: 0,
            start: Instant::now(),
            shown: false,
        }
    }

    /// Rows counted so far (newlines written).
    pub fn rows(&self) -> u64 {
        self.rows
    }
}

impl<W: Write> Drop for RowBar<W> {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

impl<W: Write> Write for RowBar<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        // memchr's vectorised count: a row is about 700 bytes with one newline
        let rows = memchr::memchr_iter(b'\n', &buf[..n]).count() as u64;
        if rows > 0 {
            self.rows += rows;
            // the clock is read every 64 rows: a row costs microseconds, a second is plenty
            if !self.shown && self.rows % 64 < rows && self.start.elapsed() > DELAY {
                self.bar.set_draw_target(ProgressDrawTarget::stderr());
                self.shown = true;
            }
            if self.shown {
                self.bar.set_position(self.rows);
            }
        }
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_row_bar_counts_rows_and_passes_bytes_through() {
        let mut out = Vec::new();
        let mut w = RowBar::new(&mut out, "x", 3);
        w.write_all(b"t,a\n1,2\n3,").unwrap();
        w.write_all(b"4\n").unwrap();
        assert_eq!(w.rows(), 3);
        drop(w);
        assert_eq!(out, b"t,a\n1,2\n3,4\n");
    }

    #[test]
    fn a_quick_stage_never_shows_its_spinner() {
        let s = Spinner::new("quick");
        assert!(s.bar.is_hidden());
        drop(s);
    }
}
