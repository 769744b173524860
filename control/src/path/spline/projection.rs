//! The projection (3.8) onto a spline: the global argmin of the distance, found by a local
//! search from the warm start and a pruned scan of the spline's sample table.

use nalgebra::Vector3;

use super::{Spline, GUESS_SAMPLES};

impl Spline {
    /// The global argmin of (3.8). A local search (safeguarded Newton) from the warm start, or
    /// without one from the nearest sample of the table, gives a candidate at distance `d`;
    /// then every piece of the curve between consecutive table samples that could hold a
    /// nearer point is searched as well, and the nearest point found wins (the warm start's on
    /// a tie). A piece of arc length `l` between samples at distances `d_a`, `d_b` from `y`
    /// lies in the ellipsoid `|x - p_a| + |x - p_b| <= l`, so no point of it is nearer than
    /// `(d_a + d_b - l) / 2`; pieces with that bound at or above `d` are skipped, and so are
    /// whole segments whose bounding sphere lies at or beyond `d`. Near the path
    /// only the piece holding the candidate and, where the curve comes back within `d`
    /// (a hairpin, an S), the pieces of the other leg pass the test.
    pub fn project(&self, y: &Vector3<f64>, warm: Option<f64>) -> f64 {
        let dist = |th: f64| (y - self.curve(th)[0]).norm();
        let mut best = match warm.and_then(|w| self.newton(y, w)) {
            Some(th) => (dist(th), th),
            None => {
                let mut near = (f64::INFINITY, 0.0);
                for (th, p) in self.guess_theta.iter().zip(&self.guess_pos) {
                    let d = (y - p).norm();
                    if d < near.0 {
                        near = (d, *th);
                    }
                }
                match self.newton(y, near.1) {
                    Some(th) if dist(th) < near.0 => (dist(th), th),
                    _ => near,
                }
            }
        };
        let m = self.guess_theta.len();
        let hi = self.domain().1;
        for (k, (c, r)) in self.seg_sphere.iter().enumerate() {
            // No point of segment k is nearer than |y - c| - r.
            if (y - c).norm() - r >= best.0 {
                continue;
            }
            let first = k * GUESS_SAMPLES;
            let mut d_a = (y - self.guess_pos[first]).norm();
            for j in first..first + GUESS_SAMPLES {
                let d_b = (y - self.guess_pos[(j + 1) % m]).norm();
                let (a, b) = (
                    self.guess_theta[j],
                    if j + 1 < m { self.guess_theta[j + 1] } else { hi },
                );
                let bound = 0.5 * (d_a + d_b - self.guess_len[j]);
                if bound < best.0 && !(best.1 > a && best.1 < b) {
                    let th = self.piece_min(y, a, b, if d_a <= d_b { a } else { b });
                    let d = dist(th);
                    if d < best.0 {
                        best = (d, th);
                    }
                }
                d_a = d_b;
            }
        }
        // The last piece of a closed spline ends at the domain's end, the start's alias.
        self.wrap(best.1)
    }

    /// Minimises `g = |y - sigma|^2 / 2` over `[a, b]` (one piece of the sample table): Newton
    /// steps where `g'' > 0`, Gauss-Newton steps otherwise, clamped to the piece and
    /// backtracked until `g` does not increase.
    fn piece_min(&self, y: &Vector3<f64>, a: f64, b: f64, start: f64) -> f64 {
        let g = |th: f64| 0.5 * (y - self.curve(th)[0]).norm_squared();
        let mut th = start;
        for _ in 0..30 {
            let [p, d1, d2, _] = self.curve(th);
            let dev = y - p;
            let g1 = -dev.dot(&d1);
            let g2 = d1.norm_squared() - dev.dot(&d2);
            let mut step = if g2 > 0.0 { -g1 / g2 } else { -g1 / d1.norm_squared() };
            let g0 = g(th);
            let mut next = (th + step).clamp(a, b);
            let mut tries = 0;
            while g(next) > g0 && tries < 20 {
                step *= 0.5;
                next = (th + step).clamp(a, b);
                tries += 1;
            }
            if tries == 20 {
                break;
            }
            let moved = (next - th).abs();
            th = next;
            if moved < 1e-13 * (1.0 + b) {
                break;
            }
        }
        th
    }

    fn wrap(&self, theta: f64) -> f64 {
        let (lo, hi) = self.domain();
        if self.closed {
            lo + (theta - lo).rem_euclid(hi - lo)
        } else {
            theta.clamp(lo, hi)
        }
    }

    /// Minimises `g = |y - sigma|^2 / 2`: Newton steps where `g'' > 0`, Gauss-Newton steps
    /// otherwise, each limited to a quarter of the local segment and backtracked until `g`
    /// decreases. Returns `None` without convergence or at a point violating `alpha < 1`.
    fn newton(&self, y: &Vector3<f64>, start: f64) -> Option<f64> {
        let mut th = self.wrap(start);
        let g = |th: f64| 0.5 * (y - self.curve(th)[0]).norm_squared();
        let (lo, hi) = self.domain();
        for _ in 0..30 {
            let [p, d1, d2, _] = self.curve(th);
            let dev = y - p;
            let g1 = -dev.dot(&d1);
            let g2 = d1.norm_squared() - dev.dot(&d2);
            let (k, _) = self.segment(th);
            let max_step = 0.25 * (self.knots[k + 1] - self.knots[k]);
            let mut step = if g2 > 0.0 { -g1 / g2 } else { -g1 / d1.norm_squared() };
            step = step.clamp(-max_step, max_step);
            let g0 = g(th);
            let mut next = self.wrap(th + step);
            let mut tries = 0;
            while g(next) > g0 && tries < 20 {
                step *= 0.5;
                next = self.wrap(th + step);
                tries += 1;
            }
            let moved = (next - th).abs();
            th = next;
            let at_bound = !self.closed && ((th <= lo && g1 > 0.0) || (th >= hi && g1 < 0.0));
            if moved < 1e-13 * (1.0 + hi - lo) || at_bound {
                let [p, d1, d2, _] = self.curve(th);
                let alpha = (y - p).dot(&d2) / d1.norm_squared();
                return if at_bound || alpha < 1.0 { Some(th) } else { None };
            }
        }
        None
    }
}
