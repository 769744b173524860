//! The model report (`pathsnap model --json`) is one consistent state: its matrices, read
//! back from their rows, satisfy the identities that tie them to the independently computed
//! fields (RNEA's torque, the twist, the kinetic energy, the quaternion).

use nalgebra::{Quaternion, SMatrix, SVector, UnitQuaternion};
use pathsnap_models::*;

type V7 = SVector<f64, 7>;

fn matrix<const R: usize, const C: usize>(name: &str, rows: &[Vec<f64>]) -> SMatrix<f64, R, C> {
    assert_eq!(rows.len(), R, "{name}: {} rows", rows.len());
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.len(), C, "{name}[{i}]: {} columns", r.len());
    }
    SMatrix::from_fn(|i, j| rows[i][j])
}

#[test]
fn the_report_matrices_satisfy_the_dynamics_identities() {
    let mut s = UniformStream::new(5);
    for set in InertiaSet::ALL {
        for tool in ToolKind::ALL {
            let model = iiwa14(set, tool).expect("model");
            for _ in 0..5 {
                let q = s.pose(&model);
                let dq = V7::from_fn(|_, _| 2.0 * s.next_f64() - 1.0);
                let ddq = V7::from_fn(|_, _| 4.0 * s.next_f64() - 2.0);
                let r = iiwa14_report(set, tool, &q, &dq, &ddq).expect("report");
                let m: SMatrix<f64, 7, 7> = matrix("mass_matrix", &r.mass_matrix);
                let c: SMatrix<f64, 7, 7> = matrix("coriolis_matrix", &r.coriolis_matrix);
                let j: SMatrix<f64, 6, 7> = matrix("jacobian", &r.jacobian);
                let rot: SMatrix<f64, 3, 3> = matrix("tcp_rot", &r.tcp_rot);
                let g = V7::from_column_slice(&r.gravity);
                let tau = V7::from_column_slice(&r.tau_rnea);
                // RNEA (recursive Newton-Euler) against M ddq + C dq + g (CRBA, C, g).
                let e_tau = (m * ddq + c * dq + g - tau).norm() / tau.norm().max(1.0);
                assert!(
                    e_tau < 1e-10,
                    "{set:?} {tool:?}: |M ddq + C dq + g - tau| = {e_tau:e} (relative)"
                );
                // The twist is J dq; the kinetic energy dq^T M dq / 2.
                let twist = SVector::<f64, 6>::from_column_slice(&r.tcp_twist);
                assert!((j * dq - twist).norm() < 1e-12, "{set:?} {tool:?}: J dq vs twist");
                let ke = 0.5 * dq.dot(&(m * dq));
                assert!(
                    (ke - r.kinetic_energy).abs() < 1e-12 * ke.max(1.0),
                    "{set:?} {tool:?}: energy"
                );
                // The rotation matrix is the quaternion's.
                let [w, x, y, z] = r.tcp_quat;
                let from_quat = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)).to_rotation_matrix();
                assert!(
                    (from_quat.matrix() - rot).norm() < 1e-12,
                    "{set:?} {tool:?}: tcp_rot vs tcp_quat"
                );
            }
        }
    }
}
