//! Orientation Snap (4.21)-(4.23): Snap-In over a grid of fixed orientations (Euler angles
//! `R_z(phi) R_y(theta) R_z(psi)`), decoupled (4.12): no translational path, so the
//! translation is only damped (`mu_t = 0`, `nu_t = nu(0)`), and the rotation snaps to the
//! nearest grid orientation within `d_0,r`.

use nalgebra::{Vector3, Vector6};

use crate::impedance::{rotational_input, stack, Tcp};
use crate::path_coordinates::path_state;
use crate::state::{ControllerState, StepContext, Workspace};
use crate::weights::{damping_weight, sigmoid_weight};

/// One Orientation Snap step: the Cartesian virtual input.
pub(crate) fn step<const N: usize>(
    ctx: &StepContext<'_, N>,
    ws: &mut Workspace<N>,
    st: &mut ControllerState<N>,
    tcp: &Tcp,
) -> Vector6<f64> {
    let p = ctx.params;
    let sp = p.snap;
    let mut vw = Vector3::zeros();
    let mut mu_r_sum = 0.0;
    let mut best = (0.5, None);
    let zero = Vector3::zeros();
    for (i, target) in ctx.grid.iter().enumerate() {
        let gs = path_state(target, &zero, &zero, &tcp.rot, None);
        let mu_r = sigmoid_weight(gs.d_r, sp.d0_r, sp.c_r);
        st.signals.orientation_mu_r[i] = mu_r;
        st.signals.orientation_d_r[i] = gs.d_r;
        ws.grid_states[i] = Some(gs);
        mu_r_sum += mu_r;
        if mu_r > 1e-12 {
            vw += mu_r * rotational_input(&gs, p, &tcp.omega, &tcp.f_r);
        }
        if mu_r > best.0 {
            best = (mu_r, Some(i));
        }
    }
    let nu_t = damping_weight(0.0, sp.c_dam_t);
    let nu_r = damping_weight(mu_r_sum, sp.c_dam_r);
    let vt = nu_t * (tcp.f_t / sp.free_mass_t - Vector3::from(sp.d_dam_t).component_mul(&tcp.vel));
    vw += nu_r * (tcp.f_r / sp.free_inertia_r - Vector3::from(sp.d_dam_r).component_mul(&tcp.omega));
    let s = &mut st.signals;
    (s.mu_t, s.mu_r, s.mu, s.nu_t, s.nu_r, s.active) = (0.0, mu_r_sum, mu_r_sum, nu_t, nu_r, best.1);
    stack(&vt, &vw)
}
