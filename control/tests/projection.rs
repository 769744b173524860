//! The spline projection (3.8) is the global argmin on curves that come back near themselves
//! (a hairpin, an S, a narrow closed loop whose legs are closer than the 4 cm tube): for
//! points around them, with no warm start, warm-started on the right leg and on the wrong
//! one, theta* is the argmin of a dense brute-force search.

use nalgebra::Vector3;
use pathsnap_control::path::{OrientationSpec, PathSpec, Waypoint};
use pathsnap_control::Path;
use pathsnap_models::UniformStream;
use pathsnap_testutil::{allocations_during, CountingAllocator};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

fn spline(name: &str, pts: &[[f64; 3]], closed: bool) -> Path {
    Path::new(PathSpec::Spline {
        name: name.into(),
        waypoints: pts
            .iter()
            .map(|p| Waypoint {
                pos: *p,
                orientation: OrientationSpec::EulerZyzDeg([0.0, 180.0, 0.0]),
            })
            .collect(),
        closed,
    })
    .expect("spline")
}

/// Legs 3 cm apart, joined by a tight turn.
fn hairpin() -> Path {
    let p = |x: f64, y: f64| [0.5 + x, y, 0.4];
    spline(
        "hairpin",
        &[
            p(-0.1, 0.0),
            p(0.0, 0.0),
            p(0.1, 0.0),
            p(0.13, 0.015),
            p(0.1, 0.03),
            p(0.0, 0.03),
            p(-0.1, 0.03),
        ],
        false,
    )
}

/// An S in a tilted plane: three legs 3.5 cm apart.
fn s_curve() -> Path {
    let p = |x: f64, y: f64| [0.5 + x, y, 0.4 + 0.3 * y];
    spline(
        "s_curve",
        &[
            p(-0.1, 0.0),
            p(0.08, 0.0),
            p(0.11, 0.0175),
            p(0.08, 0.035),
            p(-0.08, 0.035),
            p(-0.11, 0.0525),
            p(-0.08, 0.07),
            p(0.1, 0.07),
        ],
        false,
    )
}

/// A closed loop 2.5 cm wide and 25 cm long, bent out of its plane.
fn narrow_loop() -> Path {
    let p = |x: f64, y: f64| [0.5 + x, y, 0.4 + 2.0 * x * x];
    spline(
        "narrow_loop",
        &[
            p(-0.12, 0.0),
            p(0.0, -0.0125),
            p(0.12, 0.0),
            p(0.13, 0.0125),
            p(0.12, 0.025),
            p(0.0, 0.0375),
            p(-0.12, 0.025),
            p(-0.13, 0.0125),
        ],
        true,
    )
}

#[test]
fn the_spline_projection_is_global_where_the_curve_comes_back_near_itself() {
    let n = 20_000;
    let mut rng = UniformStream::new(11);
    for path in [hairpin(), s_curve(), narrow_loop()] {
        let (lo, hi) = path.domain();
        let grid_step = (hi - lo) / n as f64;
        let grid: Vec<(f64, Vector3<f64>)> = (0..=n)
            .map(|k| {
                let th = lo + grid_step * k as f64;
                (th, path.position(th))
            })
            .collect();
        let (mut worst_excess, mut worst_theta, mut ties, mut cases) = (f64::NEG_INFINITY, 0.0f64, 0, 0);
        let mut worst_tangential = 0.0f64;
        for _ in 0..150 {
            // A point up to 4 cm (the tube) from a random point of the curve.
            let th = lo + (hi - lo) * rng.next_f64();
            let off = loop {
                let v = Vector3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 2.0 - Vector3::repeat(1.0);
                if v.norm() <= 1.0 {
                    break 0.04 * v;
                }
            };
            let y = path.position(th) + off;
            let (theta_bf, d_bf) = grid
                .iter()
                .map(|(t, p)| (*t, (y - p).norm()))
                .fold((0.0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
            // Warm starts: none, the right leg, and points spread over the whole domain (the
            // wrong legs among them).
            let warms = [None, Some(theta_bf)]
                .into_iter()
                .chain((0..8).map(|k| Some(lo + (hi - lo) * (k as f64 + 0.5) / 8.0)));
            for warm in warms {
                let got = path.project(&y, warm);
                cases += 1;
                // In the domain; a closed path's end is its start, reported as the start.
                assert!(
                    got.theta >= lo && (got.theta < hi || !path.is_closed() && got.theta <= hi),
                    "{}: theta* {} outside [{lo}, {hi})",
                    path.name(),
                    got.theta
                );
                assert!(
                    got.distance <= d_bf + 1e-12,
                    "{}: y {y:?}, warm {warm:?}: theta* {} at {} m, brute force {theta_bf} at {d_bf} m",
                    path.name(),
                    got.theta,
                    got.distance
                );
                worst_excess = worst_excess.max(got.distance - d_bf);
                // (3.8)'s first-order condition: at an interior theta* the offset is normal to
                // the curve, as far as float64 resolves it. The searches accept a step when it
                // does not increase g = d^2 / 2, and g is rounded to a few eps g; near the
                // minimum g - g_min = (1 - alpha) s^2 / 2 for a tangential offset s, so s is
                // resolved to about d sqrt(eps / (1 - alpha)). Allowed: 16 times that.
                if path.is_closed() || (got.theta > lo && got.theta < hi) {
                    let s = path.sample(got.theta);
                    let tangential = (y - s.pos).dot(&s.e_par).abs();
                    let resolution = got.distance * (f64::EPSILON / (1.0 - got.alpha).max(1e-3)).sqrt();
                    worst_tangential = worst_tangential.max(tangential / resolution);
                    assert!(
                        tangential <= 16.0 * resolution,
                        "{}: y {y:?}, warm {warm:?}: theta* {} is not stationary, (y - sigma) . e_par = {tangential:e} m \
                         ({:.1} times the resolution {resolution:.1e} m)",
                        path.name(),
                        got.theta,
                        tangential / resolution
                    );
                }
                // theta* is the brute-force argmin, unless the two are a tie at the grid's
                // resolution (the grid's distance is within ~1e-8 m of the minimum).
                let mut dtheta = (got.theta - theta_bf).abs();
                if path.is_closed() {
                    dtheta = dtheta.min(hi - lo - dtheta);
                }
                if dtheta > grid_step {
                    assert!(
                        d_bf - got.distance < 1e-8,
                        "{}: theta* {} vs brute force {theta_bf}: {} m vs {d_bf} m",
                        path.name(),
                        got.theta,
                        got.distance
                    );
                    ties += 1;
                } else {
                    worst_theta = worst_theta.max(dtheta);
                }
            }
        }
        println!(
            "{}: {cases} projections, distance at most {worst_excess:.1e} m above the {n}-point search \
             (never more than 1e-12), |theta* - argmin| at most {worst_theta:.1e} (grid step {grid_step:.1e}), \
             {ties} ties, |(y - sigma) . e_par| at most {worst_tangential:.1} times d sqrt(eps / (1 - alpha))",
            path.name()
        );
    }
}

#[test]
fn a_point_between_the_legs_projects_onto_the_nearer_one_whatever_the_warm_start() {
    // Between the hairpin's legs (y = 0 and y = 0.03), 1 cm from the waypoint (0.5, 0, 0.4)
    // of the first: theta* lies on the first leg, no farther than that waypoint, even when
    // warm-started on the second leg, where a local search finds a local minimum 2 cm away.
    let path = hairpin();
    let y = Vector3::new(0.5, 0.01, 0.4);
    let (lo, hi) = path.domain();
    for warm in [None, Some(lo + 0.25 * (hi - lo)), Some(lo + 0.8 * (hi - lo))] {
        let got = path.project(&y, warm);
        let p = path.position(got.theta);
        assert!(
            got.distance <= 0.01 + 1e-12 && p.y < 0.01,
            "warm {warm:?}: theta* {} at {:?}, {} m",
            got.theta,
            p,
            got.distance
        );
    }
}

#[test]
fn the_global_projection_allocates_nothing() {
    // The control step projects every step: the global search works on the tables built at
    // construction only.
    for path in [hairpin(), s_curve(), narrow_loop()] {
        let (lo, hi) = path.domain();
        let points: Vec<(Vector3<f64>, f64)> = (0..200)
            .map(|k| {
                let th = lo + (hi - lo) * (k as f64 + 0.5) / 200.0;
                (
                    path.position(th) + Vector3::new(0.0, 0.01, 0.005),
                    lo + (hi - lo) * ((k * 7) % 200) as f64 / 200.0,
                )
            })
            .collect();
        let mut sum = 0.0;
        let n = allocations_during(|| {
            for (y, warm) in &points {
                sum += path.project(y, Some(*warm)).theta + path.project(y, None).theta;
            }
        });
        assert!(sum.is_finite());
        assert_eq!(n, 0, "{}: allocations in 400 projections", path.name());
    }
}

fn arc(sweep_deg: f64) -> Path {
    Path::new(PathSpec::Arc {
        name: "arc".into(),
        center: [0.5, 0.1, 0.3],
        axis: [0.0, 0.0, 1.0],
        start: [0.6, 0.1, 0.3],
        sweep_deg,
        orientation: OrientationSpec::EulerZyzDeg([0.0, 180.0, 0.0]),
        orientation_mode: Default::default(),
    })
    .expect("arc")
}

#[test]
fn an_open_arc_projects_every_point_onto_its_nearest_point_ends_included() {
    // Arcs of 100 and 300 deg, radius 0.1 m. Points around the whole circle (inside, outside,
    // above and below its plane), many beyond either end, and two half a degree either side
    // of the middle of the gap, where the nearer end changes: theta* against a 20 000-point
    // search over [0, L].
    for sweep_deg in [100.0f64, 300.0] {
        let path = arc(sweep_deg);
        let (c, r, l) = (Vector3::new(0.5, 0.1, 0.3), 0.1, path.length());
        let sweep = sweep_deg.to_radians();
        assert!((l - r * sweep).abs() < 1e-15);
        let middle_of_gap = (sweep_deg + 360.0) / 2.0;
        let phis = (0..72)
            .map(|i| (i as f64 + 0.5) * 5.0)
            .chain([middle_of_gap - 0.5, middle_of_gap + 0.5])
            .map(f64::to_radians);
        let n = 20_000;
        let (mut worst, mut beyond): (f64, usize) = (0.0, 0);
        for phi in phis {
            for (rho, h) in [(0.03, 0.0), (0.1, 0.02), (0.25, -0.05)] {
                let y = c + Vector3::new(rho * phi.cos(), rho * phi.sin(), h);
                let pr = path.project(&y, None);
                let best = (0..=n)
                    .map(|k| (y - path.sample(l * k as f64 / n as f64).pos).norm())
                    .fold(f64::INFINITY, f64::min);
                let got = (y - path.sample(pr.theta).pos).norm();
                let deg = phi.to_degrees();
                assert!(
                    got <= best + 1e-12,
                    "{sweep_deg} deg arc, phi {deg:.1} deg: {got} vs {best}"
                );
                worst = worst.max(got - best);
                if phi > sweep {
                    beyond += 1;
                    let end = if phi - sweep < std::f64::consts::TAU - phi {
                        l
                    } else {
                        0.0
                    };
                    assert_eq!(pr.theta, end, "{sweep_deg} deg arc, phi {deg:.1} deg: the nearer end");
                }
            }
        }
        println!(
            "{sweep_deg} deg arc: {beyond} points beyond the ends; never farther than the search (by {worst:.1e} m)"
        );
    }
}

#[test]
fn on_the_arc_axis_every_point_is_as_near_and_the_warm_start_is_kept() {
    let path = arc(100.0);
    let y = Vector3::new(0.5 + 5e-13, 0.1, 0.45);
    assert_eq!(path.project(&y, Some(0.05)).theta, 0.05);
    assert_eq!(path.project(&y, None).theta, 0.0);
    // 1e-9 off the axis the direction counts again.
    let y = Vector3::new(0.5, 0.1 + 1e-9, 0.45);
    assert!((path.project(&y, Some(0.05)).theta - 0.1 * std::f64::consts::FRAC_PI_2).abs() < 1e-12);
}
