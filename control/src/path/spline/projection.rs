//! The projection (3.8) onto a spline: the global argmin of the distance, found by a local
//! search from the warm start and a pruned scan of the spline's sample table.

use nalgebra::Vector3;

use super::{Spline, GUESS_SAMPLES};

#[cfg(test)]
thread_local! {
    /// The pieces the scan of `project` searched on this thread (tests only).
    static SEARCHED: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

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
                    #[cfg(test)]
                    SEARCHED.with(|n| n.set(n.get() + 1));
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::path::{OrientationSpec, Waypoint};

    /// Two legs 3 cm apart (y = 0 and y = 0.03, in the plane z = 0.4) joined by a tight turn.
    fn hairpin() -> Spline {
        let p = |x: f64, y: f64| Waypoint {
            pos: [0.5 + x, y, 0.4],
            orientation: OrientationSpec::EulerZyzDeg([0.0, 180.0, 0.0]),
        };
        let w = [
            p(-0.1, 0.0),
            p(0.0, 0.0),
            p(0.1, 0.0),
            p(0.13, 0.015),
            p(0.1, 0.03),
            p(0.0, 0.03),
            p(-0.1, 0.03),
        ];
        Spline::new(&w, false).expect("hairpin")
    }

    fn project_counting(s: &Spline, y: &Vector3<f64>, warm: Option<f64>) -> (f64, usize) {
        SEARCHED.with(|n| n.set(0));
        let th = s.project(y, warm);
        (th, SEARCHED.with(|n| n.get()))
    }

    #[test]
    fn near_a_lone_leg_the_scan_searches_no_piece() {
        // 1 mm off the first leg, away from the second, at the middle of each table piece of
        // its straight part. On a straight line, a piece starting s >= l/2 along from the foot
        // has d_a + d_b - l >= 2 s > 2 d (d = 1 mm, pieces about 6 mm long), so its bound is
        // above the candidate's distance; the second leg's pieces are 3 cm away. So only the
        // candidate's own piece could pass the bound, and the scan skips that one.
        let s = hairpin();
        let mut cases = 0;
        for j in 0..s.guess_theta.len() - 1 {
            let th = 0.5 * (s.guess_theta[j] + s.guess_theta[j + 1]);
            let [p, d1, _, _] = s.curve(th);
            if p.x < 0.42 || p.x > 0.58 || p.y > 0.01 {
                continue;
            }
            let normal = Vector3::z().cross(&d1).normalize();
            let y = p + 0.001 * if normal.y < 0.0 { normal } else { -normal };
            let piece = s.guess_theta[j + 1] - s.guess_theta[j];
            for warm in [None, Some(th), Some(th + 0.3 * piece), Some(s.guess_theta[j])] {
                let (got, searched) = project_counting(&s, &y, warm);
                assert!(
                    (got - th).abs() < 1e-9,
                    "piece {j}, warm {warm:?}: theta* {got} vs {th}"
                );
                assert_eq!(searched, 0, "piece {j}, warm {warm:?}: {searched} pieces searched");
                cases += 1;
            }
        }
        assert!(cases >= 40, "{cases} cases");
    }

    #[test]
    fn the_scan_searches_only_pieces_that_can_hold_a_nearer_point() {
        // A piece the scan searches has a bound (d_a + d_b - l) / 2 below the best distance
        // so far, at most the local search's d0; since d_a + d_b - l >= 2 min(d_a, d_b) - l,
        // one of its samples lies within d0 + l / 2. Points between the hairpin's legs,
        // warm-started on either leg: the scan searches no more pieces than that, and at least
        // one when the nearer leg is not the one the local search found.
        let s = hairpin();
        let m = s.guess_theta.len();
        let (lo, hi) = s.domain();
        let (mut crossings, mut total) = (0, 0);
        for i in 0..=20 {
            for k in 1..=5 {
                let y = Vector3::new(
                    0.42 + 0.008 * i as f64,
                    0.005 * k as f64,
                    0.4 + 0.002 * (k as f64 - 3.0),
                );
                for warm in [lo + 0.2 * (hi - lo), lo + 0.8 * (hi - lo)] {
                    let start = s.newton(&y, warm).expect("the local search converges");
                    let d0 = (y - s.curve(start)[0]).norm();
                    let (got, searched) = project_counting(&s, &y, Some(warm));
                    let may = (0..m - 1)
                        .filter(|&j| {
                            let (da, db) = ((y - s.guess_pos[j]).norm(), (y - s.guess_pos[j + 1]).norm());
                            da.min(db) < d0 + 0.5 * s.guess_len[j]
                        })
                        .count();
                    assert!(
                        searched <= may,
                        "y {y:?}, warm {warm}: {searched} pieces searched, {may} can hold a point within {d0} m"
                    );
                    let d = (y - s.curve(got)[0]).norm();
                    if d < d0 - 1e-9 {
                        assert!(searched >= 1, "y {y:?}: a nearer point found without a search");
                        crossings += 1;
                    }
                    total += searched;
                }
            }
        }
        println!("{crossings} projections left the local search's leg; {total} pieces searched in all");
        assert!(crossings > 50, "{crossings} projections left the local search's leg");
        assert!(total > 0);
    }

    /// Points around the hairpin: between its legs, outside them, beyond its open ends, near
    /// the turn's centres of curvature (where `g'' < 0` and the searches take Gauss-Newton
    /// steps) and off its plane.
    fn points() -> Vec<Vector3<f64>> {
        let mut pts = vec![];
        for i in 0..=16 {
            for k in 0..=6 {
                let (x, y) = (0.36 + 0.018 * i as f64, -0.03 + 0.015 * k as f64);
                pts.push(Vector3::new(x, y, 0.4 + 0.004 * (k as f64 - 3.0)));
            }
        }
        pts
    }

    /// `|(y - sigma) . e_par|` and what float64 resolves of it at that distance (see the
    /// projection test in `control/tests/projection.rs`: d sqrt(eps / (1 - alpha))).
    fn tangential(s: &Spline, y: &Vector3<f64>, th: f64) -> (f64, f64, f64) {
        let [p, d1, d2, _] = s.curve(th);
        let dev = y - p;
        let alpha = dev.dot(&d2) / d1.norm_squared();
        let resolution = dev.norm() * (f64::EPSILON / (1.0 - alpha).max(1e-3)).sqrt();
        (dev.dot(&d1.normalize()).abs(), resolution, alpha)
    }

    #[test]
    fn the_local_search_ends_at_a_minimum_no_farther_than_its_start() {
        // `newton` from every table sample: Some(theta) is a point no farther than the start,
        // stationary (to float64's resolution) with alpha < 1 (3.12), or an open end with the
        // curve leading away from y; None only where it finds no such point.
        let s = hairpin();
        let (lo, hi) = s.domain();
        let (mut some, mut none, mut ends) = (0, 0, 0);
        for y in points() {
            for &start in &s.guess_theta {
                let g = |th: f64| (y - s.curve(th)[0]).norm();
                let Some(th) = s.newton(&y, start) else {
                    none += 1;
                    continue;
                };
                some += 1;
                assert!((lo..=hi).contains(&th), "theta {th} outside [{lo}, {hi}]");
                assert!(
                    g(th) <= g(start) + 1e-15,
                    "y {y:?}, start {start}: {} m from {} m",
                    g(th),
                    g(start)
                );
                if th == lo || th == hi {
                    let [_, d1, _, _] = s.curve(th);
                    let outward = if th == hi { d1 } else { -d1 };
                    assert!(
                        (y - s.curve(th)[0]).dot(&outward) >= 0.0,
                        "y {y:?}: end {th} with the curve leading towards y"
                    );
                    ends += 1;
                } else {
                    let (t, res, alpha) = tangential(&s, &y, th);
                    assert!(
                        t <= 16.0 * res,
                        "y {y:?}, start {start}: theta {th} not stationary ({t:e} m, {res:e})"
                    );
                    assert!(alpha < 1.0, "y {y:?}, start {start}: alpha {alpha} at theta {th}");
                }
            }
        }
        println!("{some} converged ({ends} at an end), {none} refused");
        assert!(some > 20 * none && ends > 100, "{some} {none} {ends}");
    }

    #[test]
    fn a_piece_search_finds_the_nearest_point_of_its_piece() {
        // `piece_min` over every piece of the table, started at its nearer end: no farther
        // than the nearest of 200 points of the piece (ends included) and, off the piece's
        // ends, stationary to float64's resolution.
        let s = hairpin();
        let m = s.guess_theta.len();
        let mut interior = 0;
        for y in points() {
            for j in 0..m - 1 {
                let (a, b) = (s.guess_theta[j], s.guess_theta[j + 1]);
                let g = |th: f64| (y - s.curve(th)[0]).norm();
                let start = if g(a) <= g(b) { a } else { b };
                let th = s.piece_min(&y, a, b, start);
                let dense = (0..200)
                    .map(|k| g(a + (b - a) * k as f64 / 199.0))
                    .fold(f64::INFINITY, f64::min);
                assert!((a..=b).contains(&th), "theta {th} outside [{a}, {b}]");
                assert!(
                    g(th) <= dense + 1e-15,
                    "y {y:?}, piece {j}: {} m, the dense search {dense} m",
                    g(th)
                );
                if th > a && th < b {
                    let (t, res, _) = tangential(&s, &y, th);
                    assert!(
                        t <= 16.0 * res,
                        "y {y:?}, piece {j}: theta {th} not stationary ({t:e} m, {res:e})"
                    );
                    interior += 1;
                }
            }
        }
        assert!(interior > 100, "{interior} interior minima");
    }
}
