//! The identification's way through the cell: measurement poses clear of the panels and the
//! floor, chosen for the conditioning of the fit, and safe moves between them.

use nalgebra::{SVector, Vector3};
use pathsnap_models::{select_poses, BaseParameters, Data, RobotModel, UniformStream};
use pathsnap_plant::Panel;

use super::model::IdentifyOptions;
use crate::error::SimError;

type V7 = SVector<f64, 7>;

/// Points of the robot and drill to keep clear, with their radii: along every link (joint
/// origin to the next), the flange, the TCP and the corners of the drill's box.
fn clearance_of(model: &RobotModel<7>, data: &mut Data<7>, q: &V7, panels: &[Panel]) -> f64 {
    pathsnap_models::forward_kinematics(model, data, q);
    let mut best = f64::INFINITY;
    let mut check = |p: &Vector3<f64>, radius: f64, floor: bool| {
        for panel in panels {
            best = best.min(distance_to_panel(panel, p) - radius);
        }
        if floor {
            best = best.min(p.z - radius);
        }
    };
    const LINK_RADIUS: f64 = 0.07;
    for i in 1..7 {
        let (a, b) = (data.link_pos[i - 1], data.link_pos[i]);
        for k in 0..=4 {
            let p = a + (b - a) * (f64::from(k) / 4.0);
            check(&p, LINK_RADIUS, i >= 3);
        }
    }
    let (fp, fr) = (data.flange_pos, data.flange_rot);
    check(&fp, LINK_RADIUS, true);
    for k in 0..=4 {
        let p = data.link_pos[6] + (fp - data.link_pos[6]) * (f64::from(k) / 4.0);
        check(&p, LINK_RADIUS, true);
    }
    let tcp = data.tcp_pos;
    check(&tcp, 0.0, true);
    if model.tool().inertia.is_some() {
        // The drill's outline in the flange frame: from the flange to the tip along z, the
        // handle along +x (where its centre of mass lies), 8 cm wide.
        for x in [-0.04, 0.16] {
            for y in [-0.04, 0.04] {
                for z in [0.0, 0.065, 0.12] {
                    check(&(fp + fr * Vector3::new(x, y, z)), 0.0, true);
                }
            }
        }
    }
    best
}

/// Distance of a point to a panel's box [m] (0 inside).
fn distance_to_panel(panel: &Panel, p: &Vector3<f64>) -> f64 {
    let (a, b, s) = panel.local(p);
    let da = (a.abs() - 0.5 * panel.width).max(0.0);
    let db = (b.abs() - 0.5 * panel.height).max(0.0);
    let ds = (-s).max(s - panel.thickness).max(0.0);
    (da * da + db * db + ds * ds).sqrt()
}

/// Smallest clearance along the straight joint-space move `a -> b`: 21 samples, or `fine`,
/// one per 0.005 rad of the largest joint's travel (about 7 mm at the TCP at full reach,
/// finer than a panel's thickness).
fn move_clearance(model: &RobotModel<7>, data: &mut Data<7>, a: &V7, b: &V7, panels: &[Panel], fine: bool) -> f64 {
    let n = if fine {
        ((b - a).amax() / 0.005).ceil().max(20.0) as u32
    } else {
        20
    };
    (0..=n)
        .map(|k| {
            let s = f64::from(k) / f64::from(n);
            clearance_of(model, data, &(a + (b - a) * s), panels)
        })
        .fold(f64::INFINITY, f64::min)
}

/// A move is safe if it stays `bound` from everything: the clearance between measurement
/// poses, and leaving or entering the start pose (closer than that before a hole) no closer
/// than the start pose is.
fn move_is_safe(
    model: &RobotModel<7>,
    data: &mut Data<7>,
    a: &V7,
    b: &V7,
    panels: &[Panel],
    bound: f64,
    fine: bool,
) -> bool {
    move_clearance(model, data, a, b, panels, fine) >= bound
}

/// The pose with the TCP `back` metres back along its own axis (out of a hole or away from a
/// panel it points at), `up` metres higher and `inward` metres closer to the base's axis
/// (horizontally), orientation kept: damped least squares in 200
/// small steps along the straight line, so the straight joint move from `start` stays close to
/// it.
pub fn retreat_pose(model: &RobotModel<7>, start: &V7, back: f64, up: f64, inward: f64) -> V7 {
    let mut data = Data::new(model);
    pathsnap_models::forward_kinematics(model, &mut data, start);
    let (p0, r0) = (data.tcp_pos, data.tcp_rot);
    let axis = r0.column(2).into_owned();
    let radial = Vector3::new(p0.x, p0.y, 0.0)
        .try_normalize(1e-9)
        .unwrap_or_else(Vector3::x);
    let d = -axis * back + Vector3::z() * up - radial * inward;
    let mut q = *start;
    const STEPS: u32 = 200;
    for k in 1..=STEPS {
        let target = p0 + d * (f64::from(k) / f64::from(STEPS));
        for _ in 0..3 {
            let j = *pathsnap_models::tcp_jacobian(model, &mut data, &q);
            let (p, r) = (data.tcp_pos, data.tcp_rot);
            let mut e_o = Vector3::zeros();
            for i in 0..3 {
                e_o += r.column(i).cross(&r0.column(i));
            }
            let e = nalgebra::Vector6::new(
                target.x - p.x,
                target.y - p.y,
                target.z - p.z,
                0.5 * e_o.x,
                0.5 * e_o.y,
                0.5 * e_o.z,
            );
            let jjt = j * j.transpose() + nalgebra::Matrix6::identity() * 1e-4;
            if let Some(x) = jjt.cholesky() {
                q += j.transpose() * x.solve(&e);
            }
        }
    }
    let (lo, hi) = (model.q_min(), model.q_max());
    V7::from_fn(|i, _| q[i].clamp(lo[i] + 0.05, hi[i] - 0.05))
}

/// Largest joint travel of one move [rad].
const MAX_MOVE: f64 = 2.5;

/// Measurement poses from `start`: candidates uniform within the inner 70 % of the joint
/// ranges that stay `clearance` from the panels and the floor, picked greedily for the
/// information of the base gravity parameters and the load data, each reachable from the one
/// before by a safe straight joint move, and the way back.
pub fn identification_poses(
    model: &RobotModel<7>,
    panels: &[Panel],
    start: &V7,
    opts: &IdentifyOptions,
) -> Result<Route, SimError> {
    let base = BaseParameters::of_model(model);
    let mut data = Data::new(model);
    let mut stream = UniformStream::new(opts.seed);
    let (lo, hi) = (model.q_min(), model.q_max());
    let mut candidates = Vec::new();
    for _ in 0..4000 {
        let q = V7::from_fn(|i, _| {
            let mid = 0.5 * (lo[i] + hi[i]);
            mid + 0.7 * (stream.next_f64() - 0.5) * (hi[i] - lo[i])
        });
        if clearance_of(model, &mut data, &q, panels) >= opts.clearance {
            candidates.push(q);
        }
        if candidates.len() >= 400 {
            break;
        }
    }
    // First away from the panel the drill may be in front of: back along the drill axis and
    // up or down, to the first such pose that is `clearance` clear (the first measurement
    // pose), by a move no closer to anything than the start pose is.
    let start_bound = opts.clearance.min(clearance_of(model, &mut data, start, panels) - 1e-3);
    let via = [
        (0.2, 0.15, 0.0),
        (0.2, 0.0, 0.0),
        (0.3, 0.3, 0.0),
        (0.15, 0.1, 0.25),
        (0.1, 0.2, 0.3),
        (0.2, 0.0, 0.3),
        (0.1, 0.0, 0.35),
    ]
    .into_iter()
    .map(|(back, up, inward)| retreat_pose(model, start, back, up, inward))
        .find(|v| {
            clearance_of(model, &mut data, v, panels) >= opts.clearance
                && move_is_safe(model, &mut data, start, v, panels, start_bound, true)
        })
        .ok_or_else(|| {
            SimError::invalid(
                "identify",
                "the start pose",
                format!(
                    "a pose from which the drill can back off along its axis to a pose {} m clear of the panels without coming closer to one",
                    opts.clearance
                ),
            )
        })?;
    let mut chosen: Vec<V7> = vec![via];
    let mut prev = via;
    while chosen.len() < opts.poses {
        // Candidates reachable from the previous pose, at most MAX_MOVE per joint away.
        let mut reachable: Vec<V7> = candidates
            .iter()
            .filter(|c| !chosen.contains(c))
            .filter(|c| (*c - prev).amax() <= MAX_MOVE)
            .filter(|c| move_is_safe(model, &mut data, &prev, c, panels, opts.clearance, false))
            .copied()
            .collect();
        // The best one whose move also passes the fine check.
        let next = loop {
            let pick = select_poses(model, &base, &chosen, &reachable, 1);
            let Some(&i) = pick.first() else {
                break None;
            };
            if move_is_safe(model, &mut data, &prev, &reachable[i], panels, opts.clearance, true) {
                break Some(reachable[i]);
            }
            reachable.swap_remove(i);
        };
        let Some(next) = next else {
            break;
        };
        chosen.push(next);
        prev = next;
    }
    // The way back: retrace the poses, skipping ahead to the earliest one a safe move reaches
    // (the reverse of every move out is safe), then to the start.
    let mut back = Vec::new();
    let mut cur = chosen.len() - 1;
    while cur > 0 {
        let next = (0..cur)
            .find(|&k| {
                (chosen[cur] - chosen[k]).amax() <= MAX_MOVE
                    && move_is_safe(model, &mut data, &chosen[cur], &chosen[k], panels, opts.clearance, true)
            })
            .unwrap_or(cur - 1);
        back.push(chosen[next]);
        cur = next;
    }
    if !move_is_safe(model, &mut data, &via, start, panels, start_bound, true) {
        return Err(SimError::invalid(
            "identify",
            "the way back",
            "a safe move back to the start pose",
        ));
    }
    back.push(*start);
    if chosen.len() < 3 {
        return Err(SimError::invalid(
            "identify.poses",
            format!("{} safe poses found", chosen.len()),
            format!(
                "at least 3 poses {} m clear of the panels and the floor, reachable from the start pose",
                opts.clearance
            ),
        ));
    }
    Ok(Route { poses: chosen, back })
}

/// The identification's way through the cell.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    /// The measurement poses in the order visited.
    pub poses: Vec<V7>,
    /// The way back after the last pose, ending at the start pose.
    pub back: Vec<V7>,
}
