//! Payload errors of the plant's tool and the joint torque sensors.

use nalgebra::{SVector, Vector3};
use pathsnap_models::{gravity, iiwa14, Data, InertiaSet, ToolKind};
use pathsnap_plant::{Plant, PlantConfig, PlantError, PlantInput, PlantState, SensorNoise};

type V7 = SVector<f64, 7>;

fn q() -> V7 {
    V7::from([0.3, 0.7, -0.2, -1.2, 0.4, 0.9, -0.5])
}

fn plant(config: PlantConfig<7>) -> Result<Plant<7>, PlantError> {
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    Plant::new(model, config, PlantState::at_rest(q()))
}

#[test]
fn payload_errors_change_the_plants_tool() {
    let config = PlantConfig {
        tool_mass_error: 0.25,
        tool_cog_error: Vector3::new(0.02, -0.01, 0.0),
        ..PlantConfig::default()
    };
    let p = plant(config).expect("plant");
    let tool = p.model().tool().inertia.expect("tool");
    assert!((tool.mass - 1.96 * 1.25).abs() < 1e-12);
    assert!((tool.com - Vector3::new(0.074, -0.01, 0.119)).norm() < 1e-12);
    // The weight of the extra 0.49 kg, 2 cm further out, is in the plant's gravity.
    let nominal = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let mut d = Data::new(&nominal);
    let g0 = *gravity(&nominal, &mut d, &q());
    let g1 = *gravity(p.model(), &mut d, &q());
    assert!((g1 - g0).amax() > 1.0, "{g0} vs {g1}");
}

#[test]
fn payload_errors_are_validated() {
    let e = plant(PlantConfig {
        tool_mass_error: -0.95,
        ..PlantConfig::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("tool_mass_error") && e.contains("-0.9 ..= 4"), "{e}");
    let e = plant(PlantConfig {
        tool_cog_error: Vector3::new(0.0, 0.3, 0.0),
        ..PlantConfig::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("tool_cog_error[1]") && e.contains("0.2"), "{e}");
    let e = plant(PlantConfig {
        tool_mass_error: f64::NAN,
        ..PlantConfig::default()
    })
    .unwrap_err()
    .to_string();
    assert!(e.contains("tool_mass_error"), "{e}");
    // No tool mass to be wrong about.
    let bare = iiwa14(InertiaSet::LbrstackCad, ToolKind::None).expect("model");
    let e = Plant::new(
        bare,
        PlantConfig {
            tool_mass_error: 0.1,
            ..PlantConfig::default()
        },
        PlantState::at_rest(q()),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("tool without mass"), "{e}");
}

#[test]
fn torque_sensors_read_gravity_at_rest_with_their_noise() {
    let config = PlantConfig {
        sensor_noise: SensorNoise {
            seed: 3,
            tau_std: 0.1,
            ..SensorNoise::default()
        },
        ..PlantConfig::default()
    };
    let mut p = plant(config).expect("plant");
    let model = p.model().clone();
    let mut d = Data::new(&model);
    let g = *gravity(&model, &mut d, &q());
    // Commanding exactly g keeps the robot at rest; the sensors read g plus noise.
    let n = 2000;
    let mut sum = V7::zeros();
    let mut sq = 0.0;
    for _ in 0..n {
        let o = p.step(1e-3, &PlantInput::torque(g)).expect("step");
        let e = o.tau_measured - g;
        sum += e;
        sq += e.norm_squared();
        // The other signals carry no noise (their noise is off, the stream is separate).
        assert_eq!(o.tau_ext, V7::zeros());
    }
    let std = (sq / (7.0 * f64::from(n))).sqrt();
    // 14,000 samples of N(0, 0.1^2): the sample std is within 3 % of 0.1, the mean of each
    // joint's 2000 within 5 sigma = 5 * 0.1 / sqrt(2000) = 0.011 Nm.
    assert!((std - 0.1).abs() < 0.003, "noise std {std}");
    assert!((sum / f64::from(n)).amax() < 0.011);
}
