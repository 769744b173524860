//! Path Snap-In (4.1)-(4.12): every path's virtual input (4.1), weighted by the distance
//! sigmoid (4.5) and summed in the base frame, plus the damping (4.9)-(4.10) that takes over
//! away from the paths. Coupled (4.11): translation and rotation lock together with
//! `mu_i = combine(mu_t,i, mu_r,i)`; decoupled (4.12): each with its own weight. Where tubes
//! overlap the weights are scaled to sum to at most 1 (4.6).
//!
//! Without feedback the free (nu-weighted) motion is only damped; with feedback it is
//! `nu (f_e / m_free - D_dam v)`, since the thesis's free mode has no virtual mass.

use nalgebra::{Vector3, Vector6};

use crate::impedance::{stack, virtual_input, Tcp};
use crate::params::Coupling;
use crate::state::{update_path, ControllerState, StepContext, Workspace};
use crate::weights::{combine, damping_weight, sigmoid_weight};

/// The factor `1 / max(1, sum mu_i)` that makes the weights of overlapping tubes satisfy
/// (4.6) `sum mu_i <= 1`.
#[inline]
pub fn attraction_scale(mu_sum: f64) -> f64 {
    1.0 / mu_sum.max(1.0)
}

/// One Snap-In step: the Cartesian virtual input.
pub(crate) fn step<const N: usize>(
    ctx: &StepContext<'_, N>,
    ws: &mut Workspace<N>,
    st: &mut ControllerState<N>,
    tcp: &Tcp,
) -> Vector6<f64> {
    let p = ctx.params;
    let sp = p.snap;
    let (mut vt, mut vw) = (Vector3::zeros(), Vector3::zeros());
    let (mut mu_t_sum, mut mu_r_sum, mut mu_sum) = (0.0, 0.0, 0.0);
    let mut best = (0.5, None);
    for i in 0..ctx.paths.len() {
        let path = &ctx.paths[i];
        let ps = update_path(ctx, ws, st, i, tcp);
        let mu_t = if path.has_position() {
            sigmoid_weight(ps.d_t, sp.d0_t, sp.c_t)
        } else {
            0.0
        };
        let mu_r = sigmoid_weight(ps.d_r, sp.d0_r, sp.c_r);
        let mu = combine(mu_t, mu_r, sp.combination);
        let (vt_i, vw_i) = virtual_input(
            &ps,
            p,
            &tcp.omega,
            &tcp.f_t,
            &tcp.f_r,
            path.is_closed(),
            path.length(),
            None,
        );
        let (wt, wr) = match sp.coupling {
            Coupling::Coupled => (mu, mu),
            Coupling::Decoupled => (mu_t, mu_r),
        };
        vt += wt * vt_i;
        vw += wr * vw_i;
        mu_t_sum += mu_t;
        mu_r_sum += mu_r;
        mu_sum += mu;
        let k = &p.impedance.stiffness;
        let e = ps.xi - Vector3::from(p.setpoint.xi);
        let sig = &mut st.signals.paths[i];
        sig.mu_t = mu_t;
        sig.mu_r = mu_r;
        sig.mu = mu;
        sig.attraction_t = wt * (k[1] * e[1]).hypot(k[2] * e[2]);
        let active_weight = if sp.coupling == Coupling::Coupled {
            mu
        } else {
            mu_t.max(mu_r)
        };
        if active_weight > best.0 {
            best = (active_weight, Some(i));
        }
    }
    let (nu_t, nu_r) = match sp.coupling {
        Coupling::Coupled => {
            let nu = damping_weight(mu_sum, sp.c_dam_t);
            (nu, damping_weight(mu_sum, sp.c_dam_r))
        }
        Coupling::Decoupled => (
            damping_weight(mu_t_sum, sp.c_dam_t),
            damping_weight(mu_r_sum, sp.c_dam_r),
        ),
    };
    // (4.6): the weights sum to at most 1. Where tubes overlap their weighted inputs are
    // scaled by 1 / max(1, sum mu): the attraction is then a weighted mean of the paths' springs
    // and stays within the single-path bound (4.20) (see `attraction_scale`).
    let (st_t, st_r) = match sp.coupling {
        Coupling::Coupled => (attraction_scale(mu_sum), attraction_scale(mu_sum)),
        Coupling::Decoupled => (attraction_scale(mu_t_sum), attraction_scale(mu_r_sum)),
    };
    vt *= st_t;
    vw *= st_r;
    for sig in st.signals.paths.iter_mut().take(ctx.paths.len()) {
        sig.attraction_t *= st_t;
    }
    vt += nu_t * (tcp.f_t / sp.free_mass_t - Vector3::from(sp.d_dam_t).component_mul(&tcp.vel));
    vw += nu_r * (tcp.f_r / sp.free_inertia_r - Vector3::from(sp.d_dam_r).component_mul(&tcp.omega));
    let s = &mut st.signals;
    (s.mu_t, s.mu_r, s.mu, s.nu_t, s.nu_r, s.active) = (mu_t_sum, mu_r_sum, mu_sum, nu_t, nu_r, best.1);
    stack(&vt, &vw)
}
