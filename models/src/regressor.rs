//! The gravity regressor `g(q) = Y_g(q) pi` and the base (identifiable) gravity parameters.
//!
//! Gravity torques are linear in the *gravity parameters* of the bodies: per body its mass `m`
//! and first moment `m c` (`c` the centre of mass in the body's frame), 4 numbers per body.
//! The bodies are the `N` links (link `i` in the frame after `Rot_z(q_i)`) and the tool (in the
//! flange frame). With `u_j = z_j x g` (the axis of joint `j` crossed with gravity, base frame),
//! `p_j` the origin of joint `j` and `(R_b, p_b)` the pose of body `b`, the columns of body
//! `b >= j` in row `j` are
//!
//! ```text
//! d g_j / d m      = (p_b - p_j) . u_j
//! d g_j / d (m c)  = R_b^T u_j
//! ```
//!
//! and zero for bodies before joint `j` (they do not move with it). Not every parameter is
//! identifiable from gravity torques: link 1 turns about the vertical, a link's first moment
//! along its joint axis never produces a torque about that joint, and the parameters of a link
//! merge with those of its parent wherever the two cannot be told apart. [`BaseParameters`]
//! finds the identifiable combinations numerically: the regressor is stacked over many poses,
//! and a column is kept (from the tool towards the base) when it is not a linear combination of
//! the columns kept before it; every other column is written as the combination of the kept
//! ones, which gives the projection `beta = K pi` from full to base parameters with
//! `Y_g(q) pi = Y_b(q) beta` for every pose.

use nalgebra::{DMatrix, DVector, SMatrix, SVector, Vector3, Vector4};

use crate::data::Data;
use crate::kinematics::forward_kinematics;
use crate::robot::RobotModel;

/// Gravity parameters per body: `[m, m c_x, m c_y, m c_z]` [kg, kg m].
pub const PARAMS_PER_BODY: usize = 4;

/// Gravity parameters of every link and of the tool.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GravityParams<const N: usize> {
    /// Link `i` in its own frame.
    pub links: [Vector4<f64>; N],
    /// The tool in the flange frame (zero without a tool).
    pub tool: Vector4<f64>,
}

impl<const N: usize> GravityParams<N> {
    /// Number of parameters, `4 (N + 1)`.
    pub const LEN: usize = PARAMS_PER_BODY * (N + 1);

    /// All zero.
    pub fn zeros() -> Self {
        Self {
            links: [Vector4::zeros(); N],
            tool: Vector4::zeros(),
        }
    }

    /// The parameters of a model's links (as specified, the tool not merged) and its tool.
    pub fn of_model(model: &RobotModel<N>) -> Self {
        let body = |m: f64, c: &Vector3<f64>| Vector4::new(m, m * c.x, m * c.y, m * c.z);
        let spec = model.spec();
        Self {
            links: std::array::from_fn(|i| body(spec.links[i].mass, &spec.links[i].com)),
            tool: spec
                .tool
                .inertia
                .as_ref()
                .map_or_else(Vector4::zeros, |t| body(t.mass, &t.com)),
        }
    }

    /// Parameter `k` of the flat order: link 0's four, ..., link N-1's four, the tool's four.
    pub fn get(&self, k: usize) -> f64 {
        let (b, p) = (k / PARAMS_PER_BODY, k % PARAMS_PER_BODY);
        if b < N {
            self.links[b][p]
        } else {
            self.tool[p]
        }
    }

    fn set(&mut self, k: usize, v: f64) {
        let (b, p) = (k / PARAMS_PER_BODY, k % PARAMS_PER_BODY);
        if b < N {
            self.links[b][p] = v;
        } else {
            self.tool[p] = v;
        }
    }

    /// The flat vector of length [`Self::LEN`].
    pub fn to_vector(&self) -> DVector<f64> {
        DVector::from_fn(Self::LEN, |k, _| self.get(k))
    }

    /// From a flat slice of length [`Self::LEN`]; `None` for another length.
    pub fn from_slice(v: &[f64]) -> Option<Self> {
        if v.len() != Self::LEN {
            return None;
        }
        let mut p = Self::zeros();
        for (k, &x) in v.iter().enumerate() {
            p.set(k, x);
        }
        Some(p)
    }

    /// Name of parameter `k`: `links[2].m`, `links[2].mx`, ..., `tool.mz`.
    pub fn name(k: usize) -> String {
        let (b, p) = (k / PARAMS_PER_BODY, k % PARAMS_PER_BODY);
        let what = ["m", "mx", "my", "mz"][p];
        if b < N {
            format!("links[{b}].{what}")
        } else {
            format!("tool.{what}")
        }
    }
}

/// `Y_g(q)`, one `N x 4` block per body: `g(q) = sum_b links[b] * pi_b + tool * pi_tool`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GravityRegressor<const N: usize> {
    /// The block of each link `b`: its column `k` is `dg/dpi_b[k]` (`pi_b = [m, m c]`).
    pub links: [SMatrix<f64, N, PARAMS_PER_BODY>; N],
    /// The block of the tool's load data, in the flange frame.
    pub tool: SMatrix<f64, N, PARAMS_PER_BODY>,
}

impl<const N: usize> Default for GravityRegressor<N> {
    fn default() -> Self {
        Self {
            links: [SMatrix::zeros(); N],
            tool: SMatrix::zeros(),
        }
    }
}

impl<const N: usize> GravityRegressor<N> {
    /// Column `k` of the flat order of [`GravityParams`].
    pub fn column(&self, k: usize) -> SVector<f64, N> {
        let (b, p) = (k / PARAMS_PER_BODY, k % PARAMS_PER_BODY);
        if b < N {
            self.links[b].column(p).into_owned()
        } else {
            self.tool.column(p).into_owned()
        }
    }

    /// `Y_g(q) pi`. Allocation-free.
    pub fn torques(&self, pi: &GravityParams<N>) -> SVector<f64, N> {
        let mut g = self.tool * pi.tool;
        for b in 0..N {
            g += self.links[b] * pi.links[b];
        }
        g
    }

    /// Writes the regressor into rows `row0 .. row0 + N` of `dst` (`4 (N + 1)` columns).
    pub fn write_rows(&self, dst: &mut DMatrix<f64>, row0: usize) {
        for k in 0..GravityParams::<N>::LEN {
            let c = self.column(k);
            for j in 0..N {
                dst[(row0 + j, k)] = c[j];
            }
        }
    }
}

/// Fills `out` with `Y_g(q)` for the bodies of `model` (the gravity vector of the model; the
/// tool block refers to the flange frame whether or not the model has a tool). Runs the forward
/// kinematics into `data`. Allocation-free.
pub fn gravity_regressor<const N: usize>(
    model: &RobotModel<N>,
    data: &mut Data<N>,
    q: &SVector<f64, N>,
    out: &mut GravityRegressor<N>,
) {
    forward_kinematics(model, data, q);
    let g = *model.gravity();
    let flange_pos = data.flange_pos;
    for j in 0..N {
        let s = &data.joint_motion[j];
        let z = Vector3::new(s[3], s[4], s[5]);
        let u = z.cross(&g);
        let p_j = data.link_pos[j];
        let fill = |block: &mut SMatrix<f64, N, PARAMS_PER_BODY>, rot: &nalgebra::Matrix3<f64>, pos: &Vector3<f64>| {
            let r = rot.transpose() * u;
            block[(j, 0)] = (pos - p_j).dot(&u);
            block[(j, 1)] = r.x;
            block[(j, 2)] = r.y;
            block[(j, 3)] = r.z;
        };
        for b in 0..N {
            if b < j {
                out.links[b].row_mut(j).fill(0.0);
            } else {
                fill(&mut out.links[b], &data.link_rot[b], &data.link_pos[b]);
            }
        }
        // The flange frame has the last link's orientation.
        fill(&mut out.tool, &data.link_rot[N - 1], &flange_pos);
    }
}

/// A deterministic stream of uniform numbers in [0, 1) (SplitMix64), so that the base
/// parameters of a model do not depend on a random-number crate.
#[derive(Debug, Clone)]
pub struct UniformStream(u64);

impl UniformStream {
    /// A stream started from `seed`; the same seed gives the same sequence on every platform.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next number, uniform in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A pose uniform within the model's joint limits.
    pub fn pose<const N: usize>(&mut self, model: &RobotModel<N>) -> SVector<f64, N> {
        let (lo, hi) = (model.q_min(), model.q_max());
        SVector::from_fn(|i, _| lo[i] + (hi[i] - lo[i]) * self.next_f64())
    }
}

/// The regressor stacked over `poses`: `(N * poses) x 4 (N + 1)`.
pub fn stacked_regressor<const N: usize>(model: &RobotModel<N>, poses: &[SVector<f64, N>]) -> DMatrix<f64> {
    let mut data = Data::new(model);
    let mut y = GravityRegressor::default();
    let mut w = DMatrix::zeros(N * poses.len(), GravityParams::<N>::LEN);
    for (k, q) in poses.iter().enumerate() {
        gravity_regressor(model, &mut data, q, &mut y);
        y.write_rows(&mut w, k * N);
    }
    w
}

/// The identifiable gravity parameters of a robot: which full parameters are kept and how the
/// others fold into them.
#[derive(Debug, Clone, PartialEq)]
pub struct BaseParameters<const N: usize> {
    /// Indices (flat order of [`GravityParams`]) of the kept columns, ascending.
    pub independent: Vec<usize>,
    /// `K` (`r x 4 (N + 1)`): `beta = K pi`.
    pub projection: DMatrix<f64>,
}

/// Relative size below which a column counts as a combination of the kept ones: far above the
/// round-off of the stacked regressor (~1e-15 relative) and far below the smallest physical
/// contribution of an identifiable parameter.
const RANK_RTOL: f64 = 1e-9;

/// Poses used to find the base parameters.
const BASE_POSES: usize = 200;

impl<const N: usize> BaseParameters<N> {
    /// The base parameters of `model`'s kinematics and gravity, from the regressor stacked over
    /// 200 poses uniform in the joint limits (a fixed seed: the result is deterministic).
    pub fn of_model(model: &RobotModel<N>) -> Self {
        let mut s = UniformStream::new(0x5EED_0BA5_E000_0001);
        let poses: Vec<_> = (0..BASE_POSES).map(|_| s.pose(model)).collect();
        Self::from_stacked(&stacked_regressor(model, &poses))
    }

    /// From a stacked regressor (`4 (N + 1)` columns): columns are visited from the last (the
    /// tool's) to the first and kept when their component orthogonal to the kept ones exceeds
    /// `RANK_RTOL` (1e-9) of the largest column norm (modified Gram-Schmidt).
    pub fn from_stacked(w: &DMatrix<f64>) -> Self {
        let p = GravityParams::<N>::LEN;
        let scale = (0..p)
            .map(|k| w.column(k).norm())
            .fold(0.0, f64::max)
            .max(f64::MIN_POSITIVE);
        let mut basis: Vec<DVector<f64>> = Vec::new();
        let mut kept = Vec::new();
        for k in (0..p).rev() {
            let mut v = w.column(k).into_owned();
            for _ in 0..2 {
                for e in &basis {
                    let d = e.dot(&v);
                    v.axpy(-d, e, 1.0);
                }
            }
            let n = v.norm();
            if n > RANK_RTOL * scale {
                basis.push(v / n);
                kept.push(k);
            }
        }
        kept.sort_unstable();
        let r = kept.len();
        let wb = DMatrix::from_fn(w.nrows(), r, |i, c| w[(i, kept[c])]);
        // Dependent columns: W_d = W_b X, X by least squares (exact up to round-off).
        let qr = wb.clone().qr();
        let mut projection = DMatrix::zeros(r, p);
        for k in 0..p {
            if let Ok(c) = kept.binary_search(&k) {
                projection[(c, k)] = 1.0;
            } else {
                let rhs = qr.q().transpose() * w.column(k);
                let x = qr.r().solve_upper_triangular(&rhs).unwrap_or_else(|| DVector::zeros(r));
                projection.set_column(k, &x);
            }
        }
        Self {
            independent: kept,
            projection,
        }
    }

    /// Number of base parameters.
    pub fn len(&self) -> usize {
        self.independent.len()
    }

    /// `true` when no parameter is identifiable (never for a model with a moving joint).
    pub fn is_empty(&self) -> bool {
        self.independent.is_empty()
    }

    /// `beta = K pi`.
    pub fn project(&self, pi: &GravityParams<N>) -> DVector<f64> {
        &self.projection * pi.to_vector()
    }

    /// Full parameters that give the same gravity torques as `beta`: `beta` at the kept
    /// indices, zero elsewhere (not physical bodies, but `Y_g(q) pi_eq = Y_b(q) beta`).
    /// `None` if `beta` has the wrong length.
    pub fn equivalent(&self, beta: &[f64]) -> Option<GravityParams<N>> {
        if beta.len() != self.len() {
            return None;
        }
        let mut p = GravityParams::zeros();
        for (c, &k) in self.independent.iter().enumerate() {
            p.set(k, beta[c]);
        }
        Some(p)
    }

    /// Names of the base parameters: the kept full parameter each one is attached to.
    pub fn names(&self) -> Vec<String> {
        self.independent.iter().map(|&k| GravityParams::<N>::name(k)).collect()
    }

    /// The base regressor `Y_b` (kept columns) of a stacked full regressor.
    pub fn base_columns(&self, w: &DMatrix<f64>) -> DMatrix<f64> {
        DMatrix::from_fn(w.nrows(), self.len(), |i, c| w[(i, self.independent[c])])
    }
}
