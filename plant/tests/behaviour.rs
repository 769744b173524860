//! End stops, saturation, external wrenches, friction, noise and bad input.

use nalgebra::{SVector, Vector3, Vector6};
use pathsnap_models::{iiwa14, tcp_jacobian, Data, InertiaSet, ToolKind};
use pathsnap_plant::*;

type V7 = SVector<f64, 7>;

fn plant(config: PlantConfig<7>, q: V7) -> Plant<7> {
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    Plant::new(model, config, PlantState::at_rest(q)).expect("plant")
}

fn q_home() -> V7 {
    V7::from([0.0, 0.5, 0.0, -1.2, 0.0, 0.9, 0.0])
}

#[test]
fn joints_driven_into_their_limits_at_full_torque_stay_within_one_degree() {
    for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
        for joint in 0..7 {
            for sign in [1.0, -1.0] {
                let config = PlantConfig {
                    integrator,
                    internal_gravity_compensation: true,
                    ..PlantConfig::default()
                };
                let mut p = plant(config, q_home());
                let limit = if sign > 0.0 {
                    p.model().q_max()[joint]
                } else {
                    p.model().q_min()[joint]
                };
                let mut tau = V7::zeros();
                tau[joint] = sign * p.model().tau_max()[joint];
                let mut worst = 0.0f64;
                let mut reached = false;
                for _ in 0..2000 {
                    let out = *p.step(1e-3, &PlantInput::torque(tau)).expect("step");
                    assert!(out.q.iter().chain(out.qd.iter()).all(|x| x.is_finite()));
                    let beyond = sign * (out.q[joint] - limit);
                    worst = worst.max(beyond);
                    reached |= beyond > -1e-3;
                }
                assert!(reached, "{integrator:?} joint {joint} {sign}: never reached its limit");
                println!(
                    "{integrator:?} joint {joint} {sign:+}: worst {:.4} deg beyond the limit",
                    worst.to_degrees()
                );
                assert!(
                    worst.to_degrees() < 1.0,
                    "{integrator:?} joint {joint} {sign}: {:.3} deg beyond the limit",
                    worst.to_degrees()
                );
                // At rest in the stop after 2 s.
                assert!(
                    p.state().qd[joint].abs() < 0.05,
                    "{integrator:?} joint {joint}: still moving {}",
                    p.state().qd[joint]
                );
            }
        }
    }
}

#[test]
fn end_stops_survive_a_violent_impact() {
    // Joint 7 (the lightest) at 20 rad/s straight into its stop: no tunnelling, no NaN.
    for integrator in [Integrator::SemiImplicitEuler, Integrator::Rk4] {
        let mut p = plant(
            PlantConfig {
                integrator,
                ..PlantConfig::default()
            },
            q_home(),
        );
        let mut s = *p.state();
        s.q[6] = p.model().q_max()[6] - 0.01;
        s.qd[6] = 20.0;
        p.set_state(s).expect("state");
        let mut worst = 0.0f64;
        for _ in 0..500 {
            let out = *p.step(1e-3, &PlantInput::default()).expect("step");
            worst = worst.max(out.q[6] - p.model().q_max()[6]);
        }
        assert!(
            worst.to_degrees() < 5.0,
            "{integrator:?}: {:.2} deg beyond",
            worst.to_degrees()
        );
        assert!(p.state().q[6] <= p.model().q_max()[6] + 1e-3);
    }
}

#[test]
fn commanded_torques_are_saturated_at_the_iiwa_limits() {
    let mut p = plant(PlantConfig::default(), q_home());
    let tau = V7::repeat(1e4);
    let out = *p.step(1e-3, &PlantInput::torque(tau)).expect("step");
    assert!(out.torque_saturated);
    assert_eq!(out.tau_applied, *p.model().tau_max());
    let mut p = plant(PlantConfig::default(), q_home());
    let out = *p.step(1e-3, &PlantInput::torque(V7::repeat(1.0))).expect("step");
    assert!(!out.torque_saturated);
    assert_eq!(out.tau_applied, V7::repeat(1.0));
}

#[test]
fn a_tcp_wrench_is_reported_as_j_transpose_f() {
    let mut p = plant(PlantConfig::default(), q_home());
    let w = Vector6::new(10.0, -20.0, 5.0, 1.0, -0.5, 2.0);
    let out = *p
        .step(
            1e-3,
            &PlantInput {
                tcp_wrench: w,
                ..PlantInput::default()
            },
        )
        .expect("step");
    let model = p.model().clone();
    let mut d = Data::new(&model);
    let j = *tcp_jacobian(&model, &mut d, &p.state().q);
    let err = (out.tau_ext - j.transpose() * w).abs().max();
    assert!(err < 1e-12, "{err:e}");
}

#[test]
fn a_point_wrench_on_the_elbow_moves_only_the_joints_below_it() {
    let w = PointWrench {
        link: 3,
        point_in_link: Vector3::new(0.0, 0.05, 0.1),
        wrench_in_world: Vector6::new(0.0, 30.0, 0.0, 0.0, 0.0, 0.0),
    };
    let mut p = plant(PlantConfig::default(), q_home());
    let mut input = PlantInput::default();
    input.point_wrenches[0] = Some(w);
    let out = *p.step(1e-3, &input).expect("step");
    assert!(out.tau_ext.rows(0, 4).norm() > 1.0);
    assert_eq!(out.tau_ext.rows(4, 3).norm(), 0.0);
}

#[test]
fn viscous_friction_only_dissipates() {
    let config = PlantConfig {
        viscous_friction: V7::repeat(2.0),
        end_stops: EndStops {
            enabled: false,
            ..EndStops::default()
        },
        torque_saturation: false,
        ..PlantConfig::default()
    };
    let mut p = plant(config, q_home());
    let (k, v) = p.energy();
    let mut e_prev = k + v;
    for _ in 0..1000 {
        p.step(1e-3, &PlantInput::default()).expect("step");
        let (k, v) = p.energy();
        // RK4's own error is ~1e-9 J per step here; friction removes far more.
        assert!(k + v <= e_prev + 1e-7, "energy rose: {} -> {}", e_prev, k + v);
        e_prev = k + v;
    }
}

#[test]
fn sensor_noise_is_seeded_and_off_by_default() {
    let noisy = |seed| PlantConfig::<7> {
        sensor_noise: SensorNoise {
            seed,
            q_std: 1e-4,
            qd_std: 1e-3,
            tau_ext_std: 0.1,
            tau_std: 0.0,
        },
        ..PlantConfig::default()
    };
    let run = |config: PlantConfig<7>| {
        let mut p = plant(config, q_home());
        (0..100)
            .map(|_| p.step(1e-3, &PlantInput::default()).expect("step").tau_ext)
            .collect::<Vec<_>>()
    };
    assert_eq!(run(noisy(7)), run(noisy(7)));
    assert_ne!(run(noisy(7)), run(noisy(8)));
    let quiet = run(PlantConfig::default());
    assert!(quiet.iter().all(|t| t.norm() == 0.0));
    let loud = run(noisy(7));
    let mean_sq = loud.iter().map(|t| t.norm_squared()).sum::<f64>() / (7.0 * loud.len() as f64);
    // 700 samples of N(0, 0.1^2): the sample variance is within ~15 % of 0.01 with
    // overwhelming probability (the seed is fixed, so this is deterministic anyway).
    assert!((mean_sq.sqrt() - 0.1).abs() < 0.015, "noise std {}", mean_sq.sqrt());
    // Noise never touches the true state.
    let mut a = plant(noisy(1), q_home());
    let mut b = plant(PlantConfig::default(), q_home());
    for _ in 0..50 {
        a.step(1e-3, &PlantInput::default()).expect("step");
        b.step(1e-3, &PlantInput::default()).expect("step");
    }
    assert_eq!(a.state(), b.state());
}

#[test]
fn bad_input_is_rejected_and_leaves_the_state_unchanged() {
    let mut p = plant(PlantConfig::default(), q_home());
    p.step(1e-3, &PlantInput::default()).expect("step");
    let before = *p.state();
    let mut tau = V7::zeros();
    tau[3] = f64::NAN;
    let e = p.step(1e-3, &PlantInput::torque(tau)).unwrap_err();
    assert!(e.to_string().contains("input.tau[3]"), "{e}");
    let e = p
        .step(
            1e-3,
            &PlantInput {
                tcp_wrench: Vector6::new(0.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0),
                ..PlantInput::default()
            },
        )
        .unwrap_err();
    assert!(e.to_string().contains("input.tcp_wrench[1]"), "{e}");
    for dt in [0.0, -1e-3, f64::NAN] {
        let e = p.step(dt, &PlantInput::default()).unwrap_err();
        assert!(e.to_string().contains("dt"), "{e}");
    }
    let mut input = PlantInput::default();
    input.point_wrenches[1] = Some(PointWrench {
        link: 7,
        point_in_link: Vector3::zeros(),
        wrench_in_world: Vector6::zeros(),
    });
    let e = p.step(1e-3, &input).unwrap_err();
    assert!(e.to_string().contains("point_wrenches[1].link"), "{e}");
    assert_eq!(*p.state(), before);
}

#[test]
fn bad_configuration_is_rejected_with_the_field_named() {
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let cases: Vec<(PlantConfig<7>, &str)> = vec![
        (
            PlantConfig {
                substeps: 0,
                ..PlantConfig::default()
            },
            "substeps",
        ),
        (
            PlantConfig {
                end_stops: EndStops {
                    stiffness: -1.0,
                    ..EndStops::default()
                },
                ..PlantConfig::default()
            },
            "end_stops.stiffness",
        ),
        (
            PlantConfig {
                viscous_friction: V7::from([0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 0.0]),
                ..PlantConfig::default()
            },
            "viscous_friction[2]",
        ),
        (
            PlantConfig {
                sensor_noise: SensorNoise {
                    q_std: f64::NAN,
                    ..SensorNoise::default()
                },
                ..PlantConfig::default()
            },
            "sensor_noise.q_std",
        ),
    ];
    for (config, field) in cases {
        let e = Plant::new(model.clone(), config, PlantState::at_rest(q_home())).unwrap_err();
        assert!(e.to_string().contains(field), "{field}: {e}");
    }
    let mut s = PlantState::at_rest(q_home());
    s.qd[0] = f64::NAN;
    let e = Plant::new(model, PlantConfig::default(), s).unwrap_err();
    assert!(e.to_string().contains("state.qd[0]"), "{e}");
}

#[test]
fn configuration_round_trips_through_json() {
    let config = PlantConfig::<7> {
        integrator: Integrator::SemiImplicitEuler,
        substeps: 4,
        ..PlantConfig::default()
    };
    let text = serde_json::to_string(&config).expect("json");
    let back: PlantConfig<7> = serde_json::from_str(&text).expect("json");
    assert_eq!(config, back);
    let e = serde_json::from_str::<PlantConfig<7>>(r#"{"integrater": "rk4"}"#).unwrap_err();
    assert!(e.to_string().contains("integrater"), "{e}");
}

#[test]
fn a_restored_snapshot_continues_bit_for_bit_noise_included() {
    let config = PlantConfig {
        sensor_noise: SensorNoise {
            seed: 11,
            q_std: 1e-4,
            qd_std: 1e-3,
            tau_ext_std: 0.05,
            tau_std: 0.02,
        },
        ..PlantConfig::default()
    };
    let input = |k: usize| PlantInput {
        tau: V7::from_fn(|i, _| 3.0 * ((k + i) as f64 * 0.01).sin()),
        tcp_wrench: Vector6::new(5.0, -2.0, 1.0, 0.1, 0.0, -0.2) * (k as f64 * 0.02).cos(),
        ..PlantInput::default()
    };
    let mut a = plant(config.clone(), q_home());
    for k in 0..40 {
        a.step(1e-3, &input(k)).expect("step");
    }
    let snap = a.snapshot();
    // Another plant of the same configuration, elsewhere in time and in its noise streams.
    let mut b = plant(config, q_home());
    for k in 0..7 {
        b.step(1e-3, &input(k)).expect("step");
    }
    b.restore(&snap).expect("restore");
    assert_eq!(b.output(), a.output());
    assert_eq!(b.state(), a.state());
    for k in 40..80 {
        let oa = *a.step(1e-3, &input(k)).expect("step");
        let ob = *b.step(1e-3, &input(k)).expect("step");
        assert_eq!(oa, ob, "step {k}");
    }
    // The noise did act: measured and true external torques differ.
    assert!((a.output().tau_ext - a.output().tau_ext_true).norm() > 1e-3);
    // A non-finite state is refused and changes nothing.
    let mut bad = a.snapshot();
    bad.state.q[2] = f64::NAN;
    let before = b.snapshot();
    assert!(b.restore(&bad).is_err());
    assert_eq!(b.snapshot(), before);
}
