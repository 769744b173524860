//! Time-series helpers: joining channels by time, spans of a condition, decimation for drawing.

/// How old a sample may be for a sample-and-hold lookup to still use it [s]: the channels are written at every
/// control step (1 kHz), so anything older means the channel stopped.
pub(crate) const MAX_HOLD_AGE: f64 = 0.05;

/// The index of the last sample of `ts` (sorted) at or before `t`, if it is at most
/// [`MAX_HOLD_AGE`] old (sample and hold; samples of one step have the same time).
#[cfg(test)]
fn hold(ts: &[f64], t: f64) -> Option<usize> {
    let n = ts.partition_point(|&x| x <= t + 1e-7);
    let i = n.checked_sub(1)?;
    (t - ts[i] <= MAX_HOLD_AGE).then_some(i)
}

/// Sample-and-hold lookups at non-decreasing times (amortised constant time each).
pub(crate) struct Holder<'a> {
    ts: &'a [f64],
    next: usize,
}

impl<'a> Holder<'a> {
    pub(crate) fn new(ts: &'a [f64]) -> Self {
        Self { ts, next: 0 }
    }

    /// The index of the last sample at or before `t`, if it is at most [`MAX_HOLD_AGE`] old
    /// (samples of one step have the same time). `t` should not decrease between calls (if it
    /// does, this falls back to a binary search).
    pub(crate) fn at(&mut self, t: f64) -> Option<usize> {
        if self.next > 0 && self.ts[self.next - 1] > t + 1e-7 {
            self.next = self.ts.partition_point(|&x| x <= t + 1e-7);
        }
        while self.next < self.ts.len() && self.ts[self.next] <= t + 1e-7 {
            self.next += 1;
        }
        let i = self.next.checked_sub(1)?;
        (t - self.ts[i] <= MAX_HOLD_AGE).then_some(i)
    }
}

/// The time spans `[start, end]` in which `cond(i)` holds for the samples at times `ts`; a
/// span ends at the time of the first sample after it (so adjacent spans touch).
pub(crate) fn spans(ts: &[f64], mut cond: impl FnMut(usize) -> bool) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut start: Option<f64> = None;
    for (i, &t) in ts.iter().enumerate() {
        match (cond(i), start) {
            (true, None) => start = Some(t),
            (false, Some(s)) => {
                out.push((s, t));
                start = None;
            }
            _ => {}
        }
    }
    if let (Some(s), Some(&last)) = (start, ts.last()) {
        out.push((s, last));
    }
    out
}

/// A decimation bucket: its index, its minimum and its maximum point.
type Bucket = (i64, (f64, f64), (f64, f64));

/// Splits `(t, y)` samples into runs of finite values and decimates each for drawing: at
/// most two points (the minimum and the maximum, in time order) per bucket of width
/// `(t1 - t0) / buckets`, plus each run's first and last point. Peaks survive (unlike
/// plain striding), and a 60 000-sample signal drawn on a 1 500-pixel axis keeps ~3 000.
pub(crate) fn decimate(t: &[f64], y: &[f64], t_range: (f64, f64), buckets: usize) -> Vec<Vec<(f64, f64)>> {
    let (t0, t1) = t_range;
    let width = if t1 > t0 && buckets > 0 {
        (t1 - t0) / buckets as f64
    } else {
        f64::INFINITY
    };
    let mut runs = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut bucket: Option<Bucket> = None;
    let mut last: Option<(f64, f64)> = None;
    let flush_bucket = |run: &mut Vec<(f64, f64)>, b: Option<Bucket>| {
        if let Some((_, lo, hi)) = b {
            let (a, b) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
            if run.last() != Some(&a) {
                run.push(a);
            }
            if a != b {
                run.push(b);
            }
        }
    };
    for (&ti, &yi) in t.iter().zip(y) {
        if !(ti.is_finite() && yi.is_finite()) {
            flush_bucket(&mut run, bucket.take());
            if let Some(l) = last.take() {
                if run.last() != Some(&l) {
                    run.push(l);
                }
            }
            if !run.is_empty() {
                runs.push(std::mem::take(&mut run));
            }
            continue;
        }
        let p = (ti, yi);
        if run.is_empty() && bucket.is_none() {
            run.push(p);
        }
        let k = if width.is_finite() {
            ((ti - t0) / width).floor() as i64
        } else {
            0
        };
        bucket = match bucket {
            Some((bk, lo, hi)) if bk == k => Some((bk, if yi < lo.1 { p } else { lo }, if yi > hi.1 { p } else { hi })),
            other => {
                flush_bucket(&mut run, other);
                Some((k, p, p))
            }
        };
        last = Some(p);
    }
    flush_bucket(&mut run, bucket.take());
    if let Some(l) = last {
        if run.last() != Some(&l) {
            run.push(l);
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// A line segment between two data points.
pub(crate) type Segment = ((f64, f64), (f64, f64));

/// Clips the segment `a`-`b` to the rectangle `x_range` x `y_range` (Liang-Barsky); `None`
/// when no part of it lies inside.
pub(crate) fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
) -> Option<Segment> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for (p, q) in [(-dx, a.0 - x0), (dx, x1 - a.0), (-dy, a.1 - y0), (dy, y1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                lo = lo.max(r);
            } else {
                hi = hi.min(r);
            }
        }
    }
    (lo <= hi).then_some(((a.0 + lo * dx, a.1 + lo * dy), (a.0 + hi * dx, a.1 + hi * dy)))
}

/// The segments of a decimated run, clipped to the axes. Each is drawn on its own: a thick
/// polyline's miter joins at the sharp reversals of a dense signal (a few samples per pixel)
/// reach far beyond the data, and out of the axes.
pub(crate) fn clipped_segments(run: &[(f64, f64)], x_range: (f64, f64), y_range: (f64, f64)) -> Vec<Segment> {
    run.windows(2)
        .filter_map(|w| clip_segment(w[0], w[1], x_range, y_range))
        .collect()
}

/// `y` low-passed with a zero-phase triangular window of total width `width` seconds (two
/// centred moving averages of `width / 2`), over each run of finite samples; NaN stays NaN.
/// A 100 ms window takes a 23 Hz ripple (the spindle at 1400 rpm) down to 2 % of its amplitude
/// and keeps the timing of steps.
pub(crate) fn smooth(t: &[f64], y: &[f64], width: f64) -> Vec<f64> {
    let once = |y: &[f64]| -> Vec<f64> {
        let half = width / 4.0;
        let n = y.len();
        let mut out = vec![f64::NAN; n];
        let mut i = 0;
        while i < n {
            if !y[i].is_finite() {
                i += 1;
                continue;
            }
            let start = i;
            while i < n && y[i].is_finite() && t[i].is_finite() {
                i += 1;
            }
            // Prefix sums over the run [start, i).
            let mut sum = vec![0.0; i - start + 1];
            for k in start..i {
                sum[k - start + 1] = sum[k - start] + y[k];
            }
            let (mut lo, mut hi) = (start, start);
            for k in start..i {
                while t[lo] < t[k] - half {
                    lo += 1;
                }
                while hi < i && t[hi] <= t[k] + half {
                    hi += 1;
                }
                out[k] = (sum[hi - start] - sum[lo - start]) / (hi - lo) as f64;
            }
        }
        out
    };
    once(&once(y))
}

/// Finite minimum and maximum of `values`.
pub(crate) fn finite_range(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values {
        if v.is_finite() {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// The norm of a quaternion (w, x, y, z).
pub(crate) fn norm4(q: [f64; 4]) -> f64 {
    q.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// The Euclidean norm of components `range` of each row.
pub(crate) fn norms<const N: usize>(rows: &[[f64; N]], range: std::ops::Range<usize>) -> Vec<f64> {
    rows.iter()
        .map(|r| r[range.clone()].iter().map(|x| x * x).sum::<f64>().sqrt())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hold_finds_the_sample_at_or_before() {
        let ts = [0.0, 0.001, 0.002, 0.003];
        assert_eq!(hold(&ts, 0.0015), Some(1));
        assert_eq!(hold(&ts, 0.002), Some(2));
        assert_eq!(hold(&ts, -0.1), None);
        assert_eq!(hold(&ts, 1.0), None);
        let mut h = Holder::new(&ts);
        assert_eq!(h.at(0.0), Some(0));
        assert_eq!(h.at(0.0025), Some(2));
        assert_eq!(h.at(0.001), Some(1));
    }

    #[test]
    fn clipped_segments_stay_inside_the_axes() {
        let rect = ((0.0, 1.0), (-1.0, 1.0));
        // Inside: unchanged; crossing: cut at the edge; outside: dropped.
        assert_eq!(
            clip_segment((0.1, 0.0), (0.2, 0.5), rect.0, rect.1),
            Some(((0.1, 0.0), (0.2, 0.5)))
        );
        let ((_, _), (bx, by)) = clip_segment((0.5, 0.0), (0.5, 3.0), rect.0, rect.1).expect("crosses");
        assert_eq!((bx, by), (0.5, 1.0));
        assert_eq!(clip_segment((2.0, 0.0), (3.0, 0.0), rect.0, rect.1), None);
        // A ripple that overshoots a fixed axis range on both sides.
        let t: Vec<f64> = (0..2000).map(|i| i as f64 * 5e-4).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| 1.5 * (2.0 * std::f64::consts::PI * 23.0 * t).sin())
            .collect();
        let mut n = 0;
        for run in decimate(&t, &y, rect.0, 300) {
            for (a, b) in clipped_segments(&run, rect.0, rect.1) {
                for p in [a, b] {
                    assert!((0.0..=1.0).contains(&p.0) && (-1.0..=1.0).contains(&p.1), "{p:?}");
                }
                n += 1;
            }
        }
        assert!(n > 300, "{n}");
    }

    #[test]
    fn smoothing_removes_the_spindle_ripple_and_keeps_the_mean_and_steps() {
        let t: Vec<f64> = (0..4000).map(|i| i as f64 * 1e-3).collect();
        let hz = 1400.0 / 60.0;
        let y: Vec<f64> = t
            .iter()
            .map(|&t| {
                let base = if t < 2.0 { 10.0 } else { 30.0 };
                base * (1.0 + 0.15 * (2.0 * std::f64::consts::PI * hz * t).sin())
            })
            .collect();
        let s = smooth(&t, &y, 0.1);
        // Away from the step and the ends: the ripple (1.5 N at 10 N, 4.5 N at 30 N) is below
        // 2.5 % of its amplitude (the window's attenuation at 23.3 Hz is 1.9 %).
        for (i, &v) in s.iter().enumerate() {
            let ti = t[i];
            if (0.1..1.9).contains(&ti) {
                assert!((v - 10.0).abs() < 0.025 * 1.5, "{ti}: {v}");
            } else if (2.1..3.9).contains(&ti) {
                assert!((v - 30.0).abs() < 0.025 * 4.5, "{ti}: {v}");
            }
        }
        // The step stays centred at 2 s (zero phase): half way at t = 2.0.
        let k = t.iter().position(|&x| x >= 2.0).expect("step");
        assert!((s[k] - 20.0).abs() < 2.0, "{}", s[k]);
        // NaN gaps stay gaps.
        let mut yn = y.clone();
        yn[1000] = f64::NAN;
        assert!(smooth(&t, &yn, 0.1)[1000].is_nan());
    }

    #[test]
    fn spans_cover_true_runs() {
        let ts = [0.0, 1.0, 2.0, 3.0, 4.0];
        let v = [false, true, true, false, true];
        assert_eq!(spans(&ts, |i| v[i]), vec![(1.0, 3.0), (4.0, 4.0)]);
    }

    #[test]
    fn decimate_keeps_peaks_and_splits_at_nan() {
        let t: Vec<f64> = (0..10_000).map(|i| i as f64 * 1e-3).collect();
        let mut y: Vec<f64> = t.iter().map(|t| t.sin()).collect();
        y[5000] = 10.0;
        y[7000] = f64::NAN;
        let runs = decimate(&t, &y, (0.0, 10.0), 100);
        assert_eq!(runs.len(), 2);
        let n: usize = runs.iter().map(Vec::len).sum();
        assert!(n <= 2 * 100 + 6, "{n}");
        assert!(runs[0].iter().any(|p| p.1 == 10.0));
        assert_eq!(runs[0][0], (0.0, 0.0));
        assert_eq!(runs[1].last().map(|p| p.0), t.last().copied());
        for r in &runs {
            assert!(r.windows(2).all(|w| w[0].0 <= w[1].0));
        }
    }
}
