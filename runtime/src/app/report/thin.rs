//! The thinning rule of the interactive pages: which CSV rows a page keeps, so that a run of any
//! length stays small and quick to draw while no peak of any series is lost.
//!
//! - A plotted series keeps at most [`MAX_POINTS`] rows: all of them when the run has no more,
//!   else its first and last rows and, in each of `(MAX_POINTS − 2) / 2` chunks of consecutive
//!   rows of (nearly) equal length, the rows of its minimum and of its maximum, in time order.
//!   Every series is thinned on its own, so each keeps its own extremes (the global ones and
//!   one pair per chunk, about one per pixel column of a plot).
//! - The arm is drawn at [`MAX_FRAMES`] rows at most: every k-th row, k the smallest stride that
//!   fits, and always the last row. Each frame is a CSV row, written with full precision.

/// Most points per plotted series.
pub const MAX_POINTS: usize = 2000;
/// Most animation frames (rows at which the arm can be shown).
pub const MAX_FRAMES: usize = 2000;

/// The rows of `y` a plotted series keeps, ascending (see the module's rule).
pub fn series_rows(y: &[f64]) -> Vec<usize> {
    let len = y.len();
    if len <= MAX_POINTS {
        return (0..len).collect();
    }
    let chunks = (MAX_POINTS - 2) / 2;
    let mut rows = vec![0];
    for c in 0..chunks {
        let (a, b) = (len * c / chunks, len * (c + 1) / chunks);
        let (mut lo, mut hi) = (a, a);
        for i in a..b {
            if y[i] < y[lo] {
                lo = i;
            }
            if y[i] > y[hi] {
                hi = i;
            }
        }
        for i in [lo.min(hi), lo.max(hi)] {
            if rows.last() != Some(&i) {
                rows.push(i);
            }
        }
    }
    if rows.last() != Some(&(len - 1)) {
        rows.push(len - 1);
    }
    rows
}

/// The rows the arm is drawn at, ascending: a fixed stride, and the last row.
pub fn frame_rows(len: usize) -> Vec<usize> {
    if len == 0 {
        return Vec::new();
    }
    // ceil(len / stride) strided rows plus the last one stay within MAX_FRAMES
    let stride = len.div_ceil(MAX_FRAMES - 1).max(1);
    let mut rows: Vec<usize> = (0..len).step_by(stride).collect();
    if rows.last() != Some(&(len - 1)) {
        rows.push(len - 1);
    }
    rows
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn series_keep_their_extremes_within_the_budget() {
        for len in [1, 5, MAX_POINTS, MAX_POINTS + 1, 10_001, 123_457] {
            let y: Vec<f64> = (0..len)
                .map(|i| ((i as f64) * 0.37).sin() * (1.0 + (i % 7) as f64))
                .collect();
            let rows = series_rows(&y);
            assert!(rows.len() <= MAX_POINTS, "{len}: {}", rows.len());
            assert!(rows.windows(2).all(|w| w[0] < w[1]), "{len}: not ascending");
            assert_eq!((rows[0], *rows.last().unwrap()), (0, len - 1));
            let kept = |f: fn(f64, f64) -> f64| rows.iter().map(|&i| y[i]).fold(y[0], f);
            assert_eq!(kept(f64::max), y.iter().copied().fold(y[0], f64::max));
            assert_eq!(kept(f64::min), y.iter().copied().fold(y[0], f64::min));
        }
        // a lone spike anywhere survives
        let mut y = vec![0.0; 10_001];
        y[4321] = 7.0;
        assert!(series_rows(&y).contains(&4321));
    }

    #[test]
    fn frames_are_strided_rows_ending_with_the_last() {
        for len in [1, 2, 1999, 2000, 2001, 10_001, 99_999] {
            let rows = frame_rows(len);
            assert!(rows.len() <= MAX_FRAMES, "{len}: {}", rows.len());
            assert_eq!((rows[0], *rows.last().unwrap()), (0, len - 1));
        }
        assert_eq!(frame_rows(10_001)[1], 6);
    }
}
