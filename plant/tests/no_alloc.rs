//! Plant steps allocate nothing after construction.

use nalgebra::{SVector, Vector3, Vector6};
use pathsnap_models::{iiwa14, InertiaSet, ToolKind};
use pathsnap_plant::*;
use pathsnap_testutil::{allocations_during, CountingAllocator};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn ten_thousand_plant_steps_allocate_nothing() {
    for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
        let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
        let config = PlantConfig {
            integrator,
            substeps: 2,
            viscous_friction: SVector::repeat(0.5),
            sensor_noise: SensorNoise {
                seed: 3,
                q_std: 1e-5,
                qd_std: 1e-4,
                tau_ext_std: 0.05,
                tau_std: 0.1,
            },
            ..PlantConfig::default()
        };
        let q0 = SVector::<f64, 7>::from([0.0, 0.5, 0.0, -1.2, 0.0, 0.9, 0.0]);
        let mut plant = Plant::new(model, config, PlantState::at_rest(q0)).expect("plant");
        let mut input = PlantInput::default();
        input.point_wrenches[0] = Some(PointWrench {
            link: 3,
            point_in_link: Vector3::new(0.0, 0.0, 0.1),
            wrench_in_world: Vector6::repeat(1.0),
        });
        let n = allocations_during(|| {
            let mut acc = 0.0;
            for k in 0..10_000 {
                input.tau = SVector::repeat((k as f64 * 1e-3).sin() * 50.0);
                input.tcp_wrench = Vector6::repeat((k as f64 * 1e-2).cos() * 10.0);
                acc += plant.step(1e-3, &input).map(|o| o.q[0]).unwrap_or(f64::NAN);
            }
            acc
        });
        assert_eq!(n, 0, "{integrator:?}: allocations in 10,000 plant steps");
    }
}
