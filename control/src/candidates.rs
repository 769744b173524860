//! Candidate search (4.29)-(4.31): the closest point of a path inside the cone of half-angle
//! phi around the push direction `e_f` with its tip at the TCP. Exact for lines (the cone
//! condition is a quadratic in theta); for curved paths a dense sample scan followed by a
//! local refinement that respects the constraint.

use nalgebra::Vector3;

use crate::path::Path;

/// A path's constrained closest point (4.30).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Candidate {
    /// theta-bar* of (4.30).
    pub theta: f64,
    /// The closest point `sigma_t(theta-bar*)` \[m\] (base frame).
    pub point: Vector3<f64>,
    /// Distance from the TCP to `point` \[m\].
    pub distance: f64,
}

/// Samples per path for curved paths.
const SCAN: usize = 256;

/// Whether `p` lies strictly inside the cone (4.29).
#[inline]
pub fn in_cone(y: &Vector3<f64>, e_f: &Vector3<f64>, cos_phi: f64, p: &Vector3<f64>) -> bool {
    let r = p - y;
    let n = r.norm();
    n > 1e-12 && e_f.dot(&r) > cos_phi * n
}

/// The constrained closest point of `path` to `y` in the cone around the unit direction
/// `e_f`, or `None` when no point of the path lies in the cone.
pub fn constrained_closest(path: &Path, y: &Vector3<f64>, e_f: &Vector3<f64>, cos_phi: f64) -> Option<Candidate> {
    if !path.has_position() {
        return None;
    }
    if let Some((start, dir, length)) = path.as_line() {
        return line_candidate(&start, &dir, length, y, e_f, cos_phi);
    }
    scan_candidate(path, y, e_f, cos_phi)
}

fn line_candidate(
    a: &Vector3<f64>,
    d: &Vector3<f64>,
    length: f64,
    y: &Vector3<f64>,
    e: &Vector3<f64>,
    c: f64,
) -> Option<Candidate> {
    // r(theta) = w + theta d; inside: h = e.r > 0 and g = (e.r)^2 - c^2 |r|^2 > 0.
    let w = a - y;
    let (ew, ed) = (e.dot(&w), e.dot(d));
    let qa = ed * ed - c * c;
    let qb = 2.0 * ew * ed - 2.0 * c * c * w.dot(d);
    let qc = ew * ew - c * c * w.norm_squared();
    // Breakpoints: roots of g and h within [0, L].
    let mut pts = [0.0f64; 6];
    let mut n = 0;
    let mut push = |x: f64| {
        if x > 0.0 && x < length && n < 6 {
            pts[n] = x;
            n += 1;
        }
    };
    if qa.abs() > 1e-14 {
        let disc = qb * qb - 4.0 * qa * qc;
        if disc >= 0.0 {
            let s = disc.sqrt();
            push((-qb - s) / (2.0 * qa));
            push((-qb + s) / (2.0 * qa));
        }
    } else if qb.abs() > 1e-14 {
        push(-qc / qb);
    }
    if ed.abs() > 1e-14 {
        push(-ew / ed);
    }
    let mut bounds = [0.0f64; 8];
    bounds[0] = 0.0;
    bounds[1..=n].copy_from_slice(&pts[..n]);
    bounds[n + 1] = length;
    let b = &mut bounds[..n + 2];
    b.sort_by(f64::total_cmp);
    let feasible = |t: f64| {
        let r = w + t * d;
        let h = e.dot(&r);
        h > 0.0 && h * h > c * c * r.norm_squared()
    };
    let theta_u = (-w.dot(d)).clamp(0.0, length);
    let mut best: Option<Candidate> = None;
    for k in 0..b.len() - 1 {
        let (lo, hi) = (b[k], b[k + 1]);
        if hi - lo <= 0.0 || !feasible(0.5 * (lo + hi)) {
            continue;
        }
        let t = theta_u.clamp(lo, hi);
        let p = a + t * d;
        let dist = (p - y).norm();
        if best.is_none_or(|bc| dist < bc.distance) {
            best = Some(Candidate {
                theta: t,
                point: p,
                distance: dist,
            });
        }
    }
    best
}

fn scan_candidate(path: &Path, y: &Vector3<f64>, e_f: &Vector3<f64>, c: f64) -> Option<Candidate> {
    let (lo, hi) = path.domain();
    let step = (hi - lo) / SCAN as f64;
    let at = |i: usize| lo + step * i as f64;
    let mut best: Option<(usize, f64)> = None;
    for i in 0..=SCAN {
        let p = path.position(at(i));
        if in_cone(y, e_f, c, &p) {
            let d = (p - y).norm();
            if best.is_none_or(|(_, bd)| d < bd) {
                best = Some((i, d));
            }
        }
    }
    let (i, _) = best?;
    let th0 = at(i);
    // Signed parameter difference, the short way round a closed path.
    let period = hi - lo;
    let diff = |a: f64, b: f64| {
        let d = a - b;
        if path.is_closed() {
            (d + 0.5 * period).rem_euclid(period) - 0.5 * period
        } else {
            d
        }
    };
    // The unconstrained local minimum near the best sample, if it is inside the cone.
    let proj = path.project(y, Some(th0));
    let p = path.sample(proj.theta).pos;
    let dth = diff(proj.theta, th0);
    if dth.abs() <= 2.0 * step && in_cone(y, e_f, c, &p) {
        return Some(Candidate {
            theta: proj.theta,
            point: p,
            distance: (p - y).norm(),
        });
    }
    // Otherwise the minimum is on the cone boundary next to the best sample, towards the
    // unconstrained minimum: bisect between the feasible sample and its infeasible neighbour
    // (on the unwrapped parameter; `sample` wraps it).
    let toward = if dth > 0.0 { 1.0 } else { -1.0 };
    let (mut inside, mut outside) = (th0, th0 + toward * step);
    if !path.is_closed() {
        outside = outside.clamp(lo, hi);
    }
    if in_cone(y, e_f, c, &path.sample(outside).pos) {
        let p = path.sample(th0).pos;
        return Some(Candidate {
            theta: th0,
            point: p,
            distance: (p - y).norm(),
        });
    }
    for _ in 0..40 {
        let mid = 0.5 * (inside + outside);
        if in_cone(y, e_f, c, &path.sample(mid).pos) {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    let theta = path.normalize(inside);
    let p = path.sample(theta).pos;
    Some(Candidate {
        theta,
        point: p,
        distance: (p - y).norm(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;

    /// The circle of radius 0.1 m about the origin in the xy plane, from (0.1, 0, 0).
    fn seam_circle() -> Path {
        Path::new(crate::path::PathSpec::Arc {
            name: "c".into(),
            center: [0.0; 3],
            axis: [0.0, 0.0, 1.0],
            start: [0.1, 0.0, 0.0],
            sweep_deg: 360.0,
            orientation: crate::path::OrientationSpec::QuatWxyz([1.0, 0.0, 0.0, 0.0]),
            orientation_mode: crate::path::ArcOrientation::Fixed,
        })
        .unwrap()
    }

    /// Uniform numbers in [-1, 1) from a xorshift generator (deterministic).
    fn uniform(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        }
    }

    /// The distance of the closest of `pts` inside the cone, if any (brute force).
    fn closest_in_cone(
        pts: impl Iterator<Item = Vector3<f64>>,
        y: &Vector3<f64>,
        e: &Vector3<f64>,
        c: f64,
    ) -> Option<f64> {
        pts.filter(|p| in_cone(y, e, c, p))
            .map(|p| (p - y).norm())
            .fold(None, |m: Option<f64>, d| Some(m.map_or(d, |m| m.min(d))))
    }

    #[test]
    fn the_cone_is_open_its_surface_and_tip_outside() {
        // Half-angle with cos = 0.8: (4, 3, 0) lies on the surface (e.r = 4 = 0.8 |r| exactly
        // in floating point), a hair closer to the axis inside; the tip itself is not inside.
        let (y, e) = (Vector3::new(0.5, -0.25, 1.0), Vector3::x());
        let at = |r: Vector3<f64>| in_cone(&y, &e, 0.8, &(y + r));
        assert_eq!(Vector3::new(4.0, 3.0, 0.0).norm(), 5.0);
        assert!(!at(Vector3::new(4.0, 3.0, 0.0)), "on the surface");
        assert!(at(Vector3::new(4.0, 3.0 - 1e-9, 0.0)), "just inside");
        assert!(!at(Vector3::new(4.0, 3.0 + 1e-9, 0.0)), "just outside");
        assert!(!at(Vector3::zeros()), "the tip");
        // Within 1e-12 m of the tip counts as the tip (no direction to speak of).
        let near_tip = |x: f64| in_cone(&Vector3::zeros(), &e, 0.8, &Vector3::new(x, 0.0, 0.0));
        assert!(near_tip(2e-12) && !near_tip(1e-12) && !near_tip(5e-13));
    }

    #[test]
    fn line_candidates_are_the_brute_force_closest_points_of_the_cone() {
        // Lines in general position (not perpendicular to the push, TCP off their ends),
        // against the closest of 200,001 evenly spaced points of the line inside the cone: the
        // exact answer is at most half a spacing along the line from the best sample, so its
        // distance is at most that much shorter and never longer.
        let mut rnd = uniform(0x2545_f491_4f6c_dd1d);
        let (mut found, mut none) = (0, 0);
        for _ in 0..40 {
            let a = Vector3::new(rnd(), rnd(), rnd());
            let b = Vector3::new(rnd(), rnd(), rnd());
            let y = 0.3 * Vector3::new(rnd(), rnd(), rnd());
            let e = Vector3::new(rnd(), rnd(), rnd()).normalize();
            let c = (0.3 + 0.6 * rnd().abs()).min(0.95);
            let line = Path::line("l", a, b, UnitQuaternion::identity()).unwrap();
            let n = 200_000;
            let len = (b - a).norm();
            let best = closest_in_cone((0..=n).map(|k| a + (b - a) * (k as f64 / n as f64)), &y, &e, c);
            let got = constrained_closest(&line, &y, &e, c);
            match (got, best) {
                (Some(k), Some(d)) => {
                    found += 1;
                    let spacing = len / n as f64;
                    assert!(
                        k.distance <= d + 1e-12 && k.distance >= d - spacing,
                        "{} vs {d}",
                        k.distance
                    );
                    assert!((k.point - (a + k.theta * (b - a) / len)).norm() < 1e-12);
                    assert!((k.point - y).norm() == k.distance);
                    let r = k.point - y;
                    assert!(e.dot(&r) >= c * r.norm() - 1e-12, "inside the cone (or on it): {k:?}");
                }
                (None, None) => none += 1,
                // A sliver of the cone thinner than the spacing may hold no sample.
                (Some(k), None) => {
                    let r = k.point - y;
                    assert!(e.dot(&r) - c * r.norm() < 1e-6, "missed by brute force: {k:?}");
                }
                (None, Some(d)) => panic!("brute force finds a point at {d} m"),
            }
        }
        println!("{found} candidates, {none} lines outside the cone");
        assert!(found >= 10 && none >= 5, "{found} found, {none} none");
    }

    #[test]
    fn a_line_parallel_to_the_cone_s_surface_enters_it_once() {
        // Push along x with cos(phi) = 0.8; the line from (1, -1, 0) runs along (0.8, 0.6, 0),
        // parallel to the cone's upper generator, so (4.29)'s quadratic in theta is linear
        // (its leading coefficient (e.d)^2 - cos^2 = 0 exactly). It enters the cone through the
        // lower generator s (0.8, -0.6, 0) where 1 + 0.8 t = 0.8 s and -1 + 0.6 t = -0.6 s:
        // t = 0.25 / 1.2, at (7/6, -7/8, 0), 35/24 m from the TCP; the rest of the line is inside.
        let (a, d) = (Vector3::new(1.0, -1.0, 0.0), Vector3::new(0.8, 0.6, 0.0));
        let line = Path::line("l", a, a + 2.0 * d, UnitQuaternion::identity()).unwrap();
        let k = constrained_closest(&line, &Vector3::zeros(), &Vector3::x(), 0.8).unwrap();
        assert!((k.theta - 0.25 / 1.2).abs() < 1e-12, "{k:?}");
        assert!(
            (k.point - Vector3::new(7.0 / 6.0, -7.0 / 8.0, 0.0)).norm() < 1e-12,
            "{k:?}"
        );
        assert!((k.distance - 35.0 / 24.0).abs() < 1e-12, "{k:?}");
    }

    #[test]
    fn line_candidates_are_the_closest_points_inside_the_cone() {
        let line = Path::line(
            "l",
            Vector3::new(1.0, -1.0, 0.0),
            Vector3::new(1.0, 1.0, 0.0),
            UnitQuaternion::identity(),
        )
        .unwrap();
        let y = Vector3::zeros();
        let c = 45f64.to_radians().cos();
        // Pushing straight at it: the foot of the perpendicular.
        let k = constrained_closest(&line, &y, &Vector3::x(), c).unwrap();
        assert!((k.point - Vector3::new(1.0, 0.0, 0.0)).norm() < 1e-12);
        // Pushing 60 deg off: the cone (45 deg) reaches the line between 15 and 105 deg;
        // the closest feasible point is on the boundary at 15 deg: y = tan(15 deg).
        let e = Vector3::new(60f64.to_radians().cos(), 60f64.to_radians().sin(), 0.0);
        let k = constrained_closest(&line, &y, &e, c).unwrap();
        assert!((k.point.y - 15f64.to_radians().tan()).abs() < 1e-9, "{}", k.point);
        // Pushing away: nothing.
        assert!(constrained_closest(&line, &y, &-Vector3::x(), c).is_none());
        // A scan over the line as a two-point spline agrees with the exact solution.
        let spec = crate::path::PathSpec::Spline {
            name: "s".into(),
            waypoints: vec![
                crate::path::Waypoint {
                    pos: [1.0, -1.0, 0.0],
                    orientation: crate::path::OrientationSpec::QuatWxyz([1.0, 0.0, 0.0, 0.0]),
                },
                crate::path::Waypoint {
                    pos: [1.0, 1.0, 0.0],
                    orientation: crate::path::OrientationSpec::QuatWxyz([1.0, 0.0, 0.0, 0.0]),
                },
            ],
            closed: false,
        };
        let s = Path::new(spec).unwrap();
        let k2 = constrained_closest(&s, &y, &e, c).unwrap();
        assert!((k2.point.y - 15f64.to_radians().tan()).abs() < 1e-6, "{}", k2.point);
    }

    #[test]
    fn curved_path_candidates_are_the_brute_force_closest_points_of_the_cone() {
        // Circles, an open arc, open and closed splines; TCPs around them pushing in random
        // directions, or roughly at the path: the scan with its refinement against the closest of 200,001 evenly
        // spaced parameters inside the cone. The exact answer is at most half a spacing of
        // arc length from the best of them, so at most that much nearer, and the refinement
        // (projection or 40 bisections) leaves it no farther than 1e-9 m.
        use crate::path::{ArcOrientation, OrientationSpec, PathSpec, Waypoint};
        let id = || OrientationSpec::QuatWxyz([1.0, 0.0, 0.0, 0.0]);
        let arc = |sweep_deg: f64| PathSpec::Arc {
            name: "a".into(),
            center: [0.1, -0.2, 0.3],
            axis: [0.0, 0.6, 0.8],
            start: [0.4, -0.2, 0.3],
            sweep_deg,
            orientation: id(),
            orientation_mode: ArcOrientation::Fixed,
        };
        let spline = |closed: bool| PathSpec::Spline {
            name: "s".into(),
            waypoints: [
                [0.0, 0.0, 0.0],
                [0.3, 0.1, 0.0],
                [0.4, 0.4, 0.1],
                [0.1, 0.5, 0.2],
                [-0.1, 0.2, 0.1],
            ]
            .map(|pos| Waypoint { pos, orientation: id() })
            .to_vec(),
            closed,
        };
        let mut rnd = uniform(0x9e37_79b9_7f4a_7c15);
        for spec in [arc(360.0), arc(200.0), spline(false), spline(true)] {
            let path = Path::new(spec).unwrap();
            let (lo, hi) = path.domain();
            let n = 200_000;
            let spacing = path.length() / n as f64;
            let centre = (0..8)
                .map(|k| path.position(lo + (hi - lo) * k as f64 / 8.0))
                .sum::<Vector3<f64>>()
                / 8.0;
            let pts: Vec<Vector3<f64>> = (0..=n)
                .map(|k| path.position(lo + (hi - lo) * k as f64 / n as f64))
                .collect();
            let (mut found, mut none, mut worst) = (0, 0, 0.0f64);
            for j in 0..40 {
                let y = centre + 0.4 * Vector3::new(rnd(), rnd(), rnd());
                let random = Vector3::new(rnd(), rnd(), rnd());
                // Every other push roughly at the closest point of the path, so that the
                // unconstrained closest point lies inside the cone.
                let e = if j % 2 == 0 {
                    random.normalize()
                } else {
                    let near = pts
                        .iter()
                        .min_by(|p, q| (*p - y).norm().total_cmp(&(*q - y).norm()))
                        .unwrap();
                    ((near - y).normalize() + 0.2 * random).normalize()
                };
                let c = 0.5 + 0.4 * rnd().abs();
                let best = closest_in_cone(pts.iter().copied(), &y, &e, c);
                match (constrained_closest(&path, &y, &e, c), best) {
                    (Some(k), Some(d)) => {
                        found += 1;
                        worst = worst.max(k.distance - d);
                        assert!(
                            k.distance <= d + 1e-9 && k.distance >= d - spacing,
                            "{}: {} vs brute force {d} (y {y:?}, e {e:?}, c {c})",
                            path.name(),
                            k.distance
                        );
                        assert!((path.position(k.theta) - k.point).norm() < 1e-12);
                        assert!((k.point - y).norm() == k.distance);
                        let r = k.point - y;
                        assert!(e.dot(&r) >= c * r.norm() - 1e-9, "inside the cone (or on it)");
                    }
                    (None, None) => none += 1,
                    (got, best) => panic!("{}: scan {got:?}, brute force {best:?}", path.name()),
                }
            }
            println!(
                "{}: {found} candidates ({worst:.1e} m beyond the brute force at most), {none} none",
                path.name()
            );
            assert!(found >= 20, "{found} candidates");
        }
    }

    #[test]
    fn a_closed_path_s_boundary_candidate_just_before_the_seam_is_refined_across_it() {
        // The circle of radius 0.1 from (0.1, 0, 0); the TCP at (0.3, -1e-3, 0), so its closest
        // point is just before the seam (angle -0.19 deg). The cone (45 deg) has its lower
        // surface through B, the point at angle -1.5e-3 rad: the start (the best of the scan's
        // samples) is inside, the closest point outside, so the answer is B, reached by
        // bisecting from the start backwards across the seam.
        let circle = seam_circle();
        let y = Vector3::new(0.3, -1e-3, 0.0);
        let b = 0.1 * Vector3::new((-1.5e-3f64).cos(), (-1.5e-3f64).sin(), 0.0);
        let u = (b - y).normalize();
        let quarter = std::f64::consts::FRAC_PI_4;
        let e = Vector3::new(
            u.x * quarter.cos() + u.y * quarter.sin(),
            -u.x * quarter.sin() + u.y * quarter.cos(),
            0.0,
        );
        let c = quarter.cos();
        assert!(in_cone(&y, &e, c, &circle.position(0.0)), "the start is inside");
        let closest = circle.project(&y, None);
        assert!(
            !in_cone(&y, &e, c, &circle.sample(closest.theta).pos),
            "the closest point is outside"
        );
        let k = constrained_closest(&circle, &y, &e, c).unwrap();
        assert!((k.point - b).norm() < 1e-9, "{} vs {b}", k.point);
        assert!((k.theta - (circle.length() - 1.5e-4)).abs() < 1e-9, "{}", k.theta);
    }

    #[test]
    fn closed_path_candidates_do_not_jump_across_the_seam() {
        // A circle of radius 0.1 about the origin in the xy plane, starting at (0.1, 0, 0); the
        // TCP at (0.3, 0, 0) pushing at 225 deg: the cone (45 deg) meets the circle near the
        // seam; the closest feasible point is 0.2 m away, not on the far side.
        let circle = seam_circle();
        let y = Vector3::new(0.3, 1e-4, 0.0);
        let a = 225f64.to_radians();
        let e = Vector3::new(a.cos(), a.sin(), 0.0);
        let k = constrained_closest(&circle, &y, &e, 45f64.to_radians().cos()).unwrap();
        // The exact answer: the boundary ray at 180 deg (straight at -x) meets the circle at
        // (0.1, 1e-4, 0), 0.2 m away.
        assert!(
            (k.distance - 0.2).abs() < 1e-3,
            "distance {} at {}",
            k.distance,
            k.point
        );
        assert!(k.point.x > 0.09, "{}", k.point);
    }
}
