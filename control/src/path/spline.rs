//! A C2 cubic spline through waypoints (chord-length parametrisation; natural end conditions
//! for open splines, periodic for closed ones), with the orientation interpolated by a C2
//! spline of rotation vectors relative to the first waypoint's orientation, and a parallel
//! transport frame obtained by integrating the DAE (3.6) along theta once at construction.
//!
//! For a closed spline the parallel transport frame generally does not close (holonomy): the
//! residual angle is distributed linearly in arc length as a twist about the tangent, so the
//! frame is continuous across the seam (it then satisfies (3.6a) up to that constant twist).

use nalgebra::{UnitQuaternion, Vector3};

use super::sample::{orthogonal_unit, vec3, PathSample};
use super::spec::Waypoint;
use crate::error::ControlError;
use crate::rotation::right_jacobian;

mod projection;

/// Minimum distance between consecutive waypoints \[m\].
pub const MIN_WAYPOINT_DISTANCE: f64 = 1e-4;
/// Largest rotation of any waypoint relative to the first that the rotation-vector chart
/// accepts \[rad\] (the chart is singular at pi).
pub const MAX_RELATIVE_ROTATION: f64 = 0.9 * std::f64::consts::PI;
/// Parallel-transport grid points per segment.
const FRAME_GRID: usize = 32;
/// Samples per segment of the table the global projection searches (3.8).
const GUESS_SAMPLES: usize = 16;
/// Parts per segment of the arc-length quadrature.
const LENGTH_PARTS: usize = 8;

/// One cubic segment `a + b tau + c tau^2 + d tau^3`, `tau = theta - t0` in `[0, h]`.
#[derive(Debug, Clone, Copy)]
struct Cubic {
    a: Vector3<f64>,
    b: Vector3<f64>,
    c: Vector3<f64>,
    d: Vector3<f64>,
}

impl Cubic {
    fn eval(&self, tau: f64) -> [Vector3<f64>; 4] {
        let Cubic { a, b, c, d } = self;
        [
            a + tau * (b + tau * (c + tau * d)),
            b + tau * (2.0 * c + 3.0 * tau * d),
            2.0 * c + 6.0 * tau * d,
            6.0 * d,
        ]
    }
}

/// A C2 cubic spline through waypoints (chord-length parameter), its orientation a C2 spline of rotation vectors, with a precomputed parallel-transport frame.
#[derive(Debug, Clone)]
pub struct Spline {
    closed: bool,
    knots: Vec<f64>,
    pos: Vec<Cubic>,
    rotvec: Vec<Cubic>,
    rot0: UnitQuaternion<f64>,
    seg_len: Vec<f64>,
    cum_len: Vec<f64>,
    length: f64,
    /// Parallel-transport normals on a uniform grid per segment, with their theta-derivatives.
    frame_theta: Vec<f64>,
    frame_perp: Vec<Vector3<f64>>,
    frame_dperp: Vec<Vector3<f64>>,
    /// Holonomy angle removed by the closing twist (0 for open splines).
    holonomy: f64,
    guess_theta: Vec<f64>,
    guess_pos: Vec<Vector3<f64>>,
    /// Arc length of the curve from each table sample to the next (closed: the last piece
    /// runs to the end of the domain, i.e. back to the first sample).
    guess_len: Vec<f64>,
    /// Per segment a sphere (centre, radius) holding all of it.
    seg_sphere: Vec<(Vector3<f64>, f64)>,
}

/// Second derivatives of a natural (open) or periodic (closed) cubic spline through `y` at
/// knots with spacings `h` (`h.len() == segments`).
fn second_derivatives(y: &[f64], h: &[f64], closed: bool) -> Vec<f64> {
    let n = h.len();
    if closed {
        // Cyclic tridiagonal system for M_0..M_{n-1} (M_n = M_0), Sherman-Morrison.
        let yy = |k: usize| y[k % n];
        let hh = |k: usize| h[(k + n) % n];
        let mut a = vec![0.0; n];
        let mut b = vec![0.0; n];
        let mut c = vec![0.0; n];
        let mut r = vec![0.0; n];
        for k in 0..n {
            let (hm, hp) = (hh(k + n - 1), hh(k));
            a[k] = hm;
            b[k] = 2.0 * (hm + hp);
            c[k] = hp;
            r[k] = 6.0 * ((yy(k + 1) - yy(k)) / hp - (yy(k) - yy(k + n - 1)) / hm);
        }
        if n == 1 {
            return vec![0.0];
        }
        let gamma = -b[0];
        let mut bb = b.clone();
        bb[0] -= gamma;
        bb[n - 1] -= c[n - 1] * a[0] / gamma;
        let x = thomas(&a, &bb, &c, &r);
        let mut u = vec![0.0; n];
        u[0] = gamma;
        u[n - 1] = c[n - 1];
        let z = thomas(&a, &bb, &c, &u);
        let fact = (x[0] + a[0] * x[n - 1] / gamma) / (1.0 + z[0] + a[0] * z[n - 1] / gamma);
        x.iter().zip(&z).map(|(xi, zi)| xi - fact * zi).collect()
    } else {
        // Natural: M_0 = M_n = 0; interior unknowns M_1..M_{n-1}.
        let mut m = vec![0.0; n + 1];
        if n >= 2 {
            let k = n - 1;
            let mut a = vec![0.0; k];
            let mut b = vec![0.0; k];
            let mut c = vec![0.0; k];
            let mut r = vec![0.0; k];
            for i in 0..k {
                let j = i + 1;
                a[i] = h[j - 1];
                b[i] = 2.0 * (h[j - 1] + h[j]);
                c[i] = h[j];
                r[i] = 6.0 * ((y[j + 1] - y[j]) / h[j] - (y[j] - y[j - 1]) / h[j - 1]);
            }
            let x = thomas(&a, &b, &c, &r);
            m[1..n].copy_from_slice(&x);
        }
        m
    }
}

/// Solves a tridiagonal system (sub-diagonal a[1..], diagonal b, super-diagonal c[..n-1]).
fn thomas(a: &[f64], b: &[f64], c: &[f64], r: &[f64]) -> Vec<f64> {
    let n = b.len();
    let mut cp = vec![0.0; n];
    let mut dp = vec![0.0; n];
    cp[0] = c[0] / b[0];
    dp[0] = r[0] / b[0];
    for i in 1..n {
        let m = b[i] - a[i] * cp[i - 1];
        cp[i] = c[i] / m;
        dp[i] = (r[i] - a[i] * dp[i - 1]) / m;
    }
    let mut x = vec![0.0; n];
    x[n - 1] = dp[n - 1];
    for i in (0..n - 1).rev() {
        x[i] = dp[i] - cp[i] * x[i + 1];
    }
    x
}

/// Cubic segments of the spline through the 3-vectors `pts` (closed: `pts[n] = pts[0]`).
fn cubics(pts: &[Vector3<f64>], h: &[f64], closed: bool) -> Vec<Cubic> {
    let segs = h.len();
    let mut m = [vec![], vec![], vec![]];
    for (axis, mm) in m.iter_mut().enumerate() {
        let y: Vec<f64> = pts.iter().map(|p| p[axis]).collect();
        *mm = second_derivatives(&y, h, closed);
    }
    let m_at = |k: usize| {
        let k = if closed { k % segs } else { k };
        Vector3::new(m[0][k], m[1][k], m[2][k])
    };
    (0..segs)
        .map(|k| {
            let (y0, y1) = (pts[k], pts[(k + 1) % pts.len()]);
            let (m0, m1) = (m_at(k), m_at(k + 1));
            let hk = h[k];
            Cubic {
                a: y0,
                b: (y1 - y0) / hk - hk * (2.0 * m0 + m1) / 6.0,
                c: m0 / 2.0,
                d: (m1 - m0) / (6.0 * hk),
            }
        })
        .collect()
}

/// 5-point Gauss-Legendre nodes and weights on [-1, 1].
const GL5: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

impl Spline {
    /// A spline through `waypoints`; refused, naming the waypoint, when there are too few, two consecutive ones nearly coincide or an orientation turns too far from the first.
    pub fn new(waypoints: &[Waypoint], closed: bool) -> Result<Self, ControlError> {
        let need = if closed { 3 } else { 2 };
        if waypoints.len() < need {
            return Err(ControlError::invalid(
                "waypoints",
                format!("{} waypoints", waypoints.len()),
                format!(
                    "at least {need} for a{} spline",
                    if closed { " closed" } else { "n open" }
                ),
            ));
        }
        let mut pts = Vec::with_capacity(waypoints.len() + 1);
        let mut quats = Vec::with_capacity(waypoints.len());
        for (k, w) in waypoints.iter().enumerate() {
            pts.push(vec3(&format!("waypoints[{k}].pos"), &w.pos)?);
            quats.push(w.orientation.to_quat(&format!("waypoints[{k}].orientation"))?);
        }
        let n = pts.len();
        let segs = if closed { n } else { n - 1 };
        let mut h = Vec::with_capacity(segs);
        for k in 0..segs {
            let d = (pts[(k + 1) % n] - pts[k]).norm();
            if d < MIN_WAYPOINT_DISTANCE {
                return Err(ControlError::invalid(
                    format!("waypoints[{}].pos", (k + 1) % n),
                    format!("{d:e} m from waypoints[{k}]"),
                    format!("consecutive waypoints at least {MIN_WAYPOINT_DISTANCE} m apart"),
                ));
            }
            h.push(d);
        }
        // Rotation vectors relative to the first orientation, with continuous quaternion signs.
        let rot0 = quats[0];
        let mut prev = nalgebra::Quaternion::new(1.0, 0.0, 0.0, 0.0);
        let mut rv = Vec::with_capacity(n + 1);
        for (k, q) in quats.iter().enumerate() {
            let mut rel = (rot0.inverse() * q).into_inner();
            if rel.dot(&prev) < 0.0 {
                rel = -rel;
            }
            prev = rel;
            let v = rel.imag();
            let s = v.norm();
            let r = if s < 1e-15 {
                2.0 * v / rel.w
            } else {
                2.0 * s.atan2(rel.w) * v / s
            };
            if r.norm() > MAX_RELATIVE_ROTATION {
                return Err(ControlError::invalid(
                    format!("waypoints[{k}].orientation"),
                    format!("{:.1} deg from waypoints[0]", r.norm().to_degrees()),
                    format!(
                        "at most {:.0} deg from the first waypoint's orientation",
                        MAX_RELATIVE_ROTATION.to_degrees()
                    ),
                ));
            }
            rv.push(r);
        }
        if closed {
            pts.push(pts[0]);
            rv.push(rv[0]);
        }
        let mut knots = Vec::with_capacity(segs + 1);
        knots.push(0.0);
        for hk in &h {
            knots.push(knots[knots.len() - 1] + hk);
        }
        let pos = cubics(&pts[..], &h, closed);
        let rotvec = cubics(&rv[..], &h, closed);
        let mut s = Self {
            closed,
            knots,
            pos,
            rotvec,
            rot0,
            seg_len: vec![],
            cum_len: vec![],
            length: 0.0,
            frame_theta: vec![],
            frame_perp: vec![],
            frame_dperp: vec![],
            holonomy: 0.0,
            guess_theta: vec![],
            guess_pos: vec![],
            guess_len: vec![],
            seg_sphere: vec![],
        };
        s.seg_len = (0..segs).map(|k| s.partial_length(k, h[k])).collect();
        s.cum_len = std::iter::once(0.0)
            .chain(s.seg_len.iter().scan(0.0, |acc, l| {
                *acc += l;
                Some(*acc)
            }))
            .collect();
        s.length = s.cum_len[segs];
        // Regularity (3.3): sigma_t' must not vanish (a hairpin through coincident turning
        // points would make the tangent undefined).
        let min_speed = 1e-6;
        for (k, hk) in h.iter().enumerate() {
            for j in 0..=FRAME_GRID {
                let tau = hk * j as f64 / FRAME_GRID as f64;
                let speed = s.pos[k].eval(tau)[1].norm();
                if speed.is_nan() || speed <= min_speed {
                    return Err(ControlError::invalid(
                        format!("waypoints[{}..={}]", k, (k + 1) % n),
                        format!("|sigma'| = {speed:e} at theta = {:.4}", s.knots[k] + tau),
                        "a regular curve (3.3): waypoints that do not turn back on themselves",
                    ));
                }
            }
        }
        s.build_frame();
        for (k, hk) in h.iter().enumerate() {
            for j in 0..GUESS_SAMPLES {
                let th = s.knots[k] + hk * j as f64 / GUESS_SAMPLES as f64;
                s.guess_theta.push(th);
                s.guess_pos.push(s.pos[k].eval(th - s.knots[k])[0]);
            }
        }
        if !closed {
            s.guess_theta.push(s.knots[segs]);
            s.guess_pos.push(s.pos[segs - 1].eval(h[segs - 1])[0]);
        }
        // Each piece's length by Gauss-Legendre on the piece itself, with a relative margin of
        // 1e-6 (far above the quadrature's error on a sixteenth of a segment) so that the
        // ellipsoid bound of `project` holds.
        let pieces = if closed {
            s.guess_theta.len()
        } else {
            s.guess_theta.len() - 1
        };
        s.guess_len = (0..pieces)
            .map(|j| {
                let (k, t0) = s.segment(s.guess_theta[j]);
                let half = 0.5 * h[k] / GUESS_SAMPLES as f64;
                let l: f64 = GL5
                    .iter()
                    .map(|(x, w)| w * s.pos[k].eval(t0 + half * (1.0 + x))[1].norm())
                    .sum::<f64>()
                    * half;
                l * (1.0 + 1e-6)
            })
            .collect();
        // A point of a piece lies within l / 2 of one of its two samples, so a sphere about a
        // segment's mean sample through its farthest sample, widened by half its longest
        // piece, holds the whole segment.
        let m = s.guess_theta.len();
        s.seg_sphere = (0..segs)
            .map(|k| {
                let idx = |i: usize| (k * GUESS_SAMPLES + i) % m;
                let c =
                    (0..=GUESS_SAMPLES).map(|i| s.guess_pos[idx(i)]).sum::<Vector3<f64>>() / (GUESS_SAMPLES + 1) as f64;
                let r = (0..=GUESS_SAMPLES)
                    .map(|i| (s.guess_pos[idx(i)] - c).norm())
                    .fold(0.0, f64::max);
                let l = (0..GUESS_SAMPLES)
                    .map(|i| s.guess_len[k * GUESS_SAMPLES + i])
                    .fold(0.0, f64::max);
                (c, r + 0.5 * l)
            })
            .collect();
        Ok(s)
    }

    /// Whether the spline closes back to its first waypoint.
    pub fn closed(&self) -> bool {
        self.closed
    }
    /// The parameter's range `[0, total chord length]`.
    pub fn domain(&self) -> (f64, f64) {
        (0.0, self.knots[self.knots.len() - 1])
    }
    /// Arc length \[m\] (integrated along the spline).
    pub fn length(&self) -> f64 {
        self.length
    }

    fn segment(&self, theta: f64) -> (usize, f64) {
        let segs = self.pos.len();
        let k = match self.knots.binary_search_by(|t| t.total_cmp(&theta)) {
            Ok(i) => i.min(segs - 1),
            Err(i) => i.saturating_sub(1).min(segs - 1),
        };
        (k, theta - self.knots[k])
    }

    /// Arc length of segment k from its start to `tau`: 5-point Gauss-Legendre on each of
    /// [`LENGTH_PARTS`] equal parts (one rule over a whole segment was 2e-4 m off on a closed
    /// spline whose speed varies strongly).
    fn partial_length(&self, k: usize, tau: f64) -> f64 {
        let half = 0.5 * tau / LENGTH_PARTS as f64;
        (0..LENGTH_PARTS)
            .map(|p| {
                let a = 2.0 * half * p as f64;
                GL5.iter()
                    .map(|(x, w)| w * self.pos[k].eval(a + half * (1.0 + x))[1].norm())
                    .sum::<f64>()
            })
            .sum::<f64>()
            * half
    }

    /// `sigma_t(theta)` only.
    pub fn position(&self, theta: f64) -> Vector3<f64> {
        self.curve(theta)[0]
    }

    fn curve(&self, theta: f64) -> [Vector3<f64>; 4] {
        let (k, tau) = self.segment(theta);
        self.pos[k].eval(tau)
    }

    fn tangent_and_derivative(&self, theta: f64) -> (Vector3<f64>, Vector3<f64>) {
        let [_, d1, d2, _] = self.curve(theta);
        let n = d1.norm();
        let t = d1 / n;
        (t, (d2 - t * t.dot(&d2)) / n)
    }

    /// Integrates `e_perp' = -(e_par' . e_perp) e_par` (3.6a) with RK4 on a fine grid,
    /// re-orthonormalising against the exact tangent after every step (3.6b), (3.6c).
    fn build_frame(&mut self) {
        let (t0, _) = self.tangent_and_derivative(0.0);
        let mut e = orthogonal_unit(&t0);
        let rhs = |s: &Self, th: f64, e: &Vector3<f64>| {
            let (t, dt) = s.tangent_and_derivative(th);
            -t * dt.dot(e)
        };
        let segs = self.pos.len();
        for k in 0..segs {
            let h = self.knots[k + 1] - self.knots[k];
            let dh = h / FRAME_GRID as f64;
            for j in 0..FRAME_GRID {
                let th = self.knots[k] + j as f64 * dh;
                self.frame_theta.push(th);
                self.frame_perp.push(e);
                self.frame_dperp.push(rhs(self, th, &e));
                const SUB: usize = 4;
                let hs = dh / SUB as f64;
                for m in 0..SUB {
                    let x = th + m as f64 * hs;
                    let k1 = rhs(self, x, &e);
                    let k2 = rhs(self, x + 0.5 * hs, &(e + 0.5 * hs * k1));
                    let k3 = rhs(self, x + 0.5 * hs, &(e + 0.5 * hs * k2));
                    let k4 = rhs(self, x + hs, &(e + hs * k3));
                    e += hs / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
                    let (t, _) = self.tangent_and_derivative(x + hs);
                    e = (e - t * t.dot(&e)).normalize();
                }
            }
        }
        let end = self.knots[segs];
        self.frame_theta.push(end);
        self.frame_perp.push(e);
        self.frame_dperp.push(rhs(self, end, &e));
        if self.closed {
            // Signed angle from the start normal to the transported one, about the tangent.
            let e0 = self.frame_perp[0];
            let b0 = t0.cross(&e0);
            self.holonomy = e.dot(&b0).atan2(e.dot(&e0));
        }
    }

    /// The transported normal at theta (cubic Hermite on the grid), orthonormalised.
    fn transported_perp(&self, theta: f64, t: &Vector3<f64>) -> Vector3<f64> {
        let i = match self.frame_theta.binary_search_by(|x| x.total_cmp(&theta)) {
            Ok(i) => i.min(self.frame_theta.len() - 2),
            Err(i) => i.saturating_sub(1).min(self.frame_theta.len() - 2),
        };
        let (x0, x1) = (self.frame_theta[i], self.frame_theta[i + 1]);
        let h = x1 - x0;
        let s = ((theta - x0) / h).clamp(0.0, 1.0);
        let (s2, s3) = (s * s, s * s * s);
        let e = (2.0 * s3 - 3.0 * s2 + 1.0) * self.frame_perp[i]
            + (s3 - 2.0 * s2 + s) * h * self.frame_dperp[i]
            + (-2.0 * s3 + 3.0 * s2) * self.frame_perp[i + 1]
            + (s3 - s2) * h * self.frame_dperp[i + 1];
        (e - t * t.dot(&e)).normalize()
    }

    fn arc_length(&self, theta: f64) -> f64 {
        let (k, tau) = self.segment(theta);
        self.cum_len[k] + self.partial_length(k, tau)
    }

    fn rotation(&self, theta: f64) -> (UnitQuaternion<f64>, Vector3<f64>) {
        let (k, tau) = self.segment(theta);
        let [r, dr, _, _] = self.rotvec[k].eval(tau);
        let q = self.rot0 * UnitQuaternion::from_scaled_axis(r);
        // Base-frame angular velocity per unit theta: R J_r(r) r'.
        (q, q * (right_jacobian(&r) * dr))
    }

    /// The sample at parameter `theta` (wrapped when closed, extended along the tangent beyond an open end).
    pub fn sample(&self, theta: f64) -> PathSample {
        let [pos, d1, d2, d3] = self.curve(theta);
        let n = d1.norm();
        let e_par = d1 / n;
        let de_par = (d2 - e_par * e_par.dot(&d2)) / n;
        let mut e_perp = self.transported_perp(theta, &e_par);
        let arc_length = self.arc_length(theta);
        let mut twist_rate = 0.0;
        if self.closed && self.holonomy != 0.0 {
            let psi = -self.holonomy * arc_length / self.length;
            twist_rate = -self.holonomy * n / self.length;
            let b = e_par.cross(&e_perp);
            e_perp = psi.cos() * e_perp + psi.sin() * b;
        }
        let e_bin = e_par.cross(&e_perp);
        let de_perp = -e_par * de_par.dot(&e_perp) + twist_rate * e_bin;
        let de_bin = de_par.cross(&e_perp) + e_par.cross(&de_perp);
        let (rot, w) = self.rotation(theta);
        // dw/dtheta by a central difference of the smooth w(theta) (a feed-forward term only).
        let (lo, hi) = self.domain();
        let hstep = 1e-5 * (hi - lo).max(1e-3);
        let (ta, tb) = if self.closed {
            (theta - hstep, theta + hstep)
        } else {
            ((theta - hstep).max(lo), (theta + hstep).min(hi))
        };
        let wrap = |t: f64| {
            if self.closed {
                lo + (t - lo).rem_euclid(hi - lo)
            } else {
                t
            }
        };
        let dw = (self.rotation(wrap(tb)).1 - self.rotation(wrap(ta)).1) / (tb - ta);
        PathSample {
            theta,
            pos,
            d1,
            d2,
            d3,
            e_par,
            e_perp,
            e_bin,
            de_par,
            de_perp,
            de_bin,
            rot,
            w,
            dw,
            arc_length,
        }
    }
}
