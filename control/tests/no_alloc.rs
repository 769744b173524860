//! Controller steps allocate nothing after construction, in every mode.

mod common;

use common::*;
use nalgebra::Vector3;
use pathsnap_control::*;
use pathsnap_testutil::{allocations_during, CountingAllocator};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

#[test]
fn ten_thousand_controller_steps_allocate_nothing() {
    let (p, q) = tcp_at(&q_start());
    let paths: Vec<Path> = (0..3)
        .map(|k| {
            line_through(
                &format!("p{k}"),
                p + Vector3::new(0.0, 0.05 * k as f64, 0.0),
                q * Vector3::z(),
                0.1,
                0.1,
                q,
            )
        })
        .collect();
    for (preset, mode) in [
        (Preset::SnapIn, Mode::GravityCompensation),
        (Preset::SnapIn, Mode::PathFollowing { path: 1 }),
        (Preset::SnapIn, Mode::SnapIn),
        (Preset::TeachIn, Mode::OrientationSnap),
    ] {
        for (feedback, identified) in [(false, false), (true, false), (false, true)] {
            let mut l = Loop::new(q_start(), params(preset, feedback), paths.clone(), mode);
            if identified {
                // Installed gravity parameters are evaluated in every step.
                let pi = pathsnap_models::GravityParams::of_model(l.ctrl.model());
                l.ctrl.set_gravity_parameters(Some(pi)).expect("install");
            }
            l.step(force(Vector3::zeros()));
            let n = allocations_during(|| {
                for k in 0..10_000 {
                    let f = 5.0 * (k as f64 * 1e-3).sin();
                    l.step(force(Vector3::new(f, 0.0, f)));
                }
            });
            assert_eq!(
                n, 0,
                "{mode:?} feedback {feedback} identified {identified}: allocations in 10,000 steps"
            );
        }
    }
}

#[test]
fn path_switch_allocates_nothing_through_a_whole_switch() {
    let q0 = q_before_hole(1);
    let (y, q) = tcp_at(&q0);
    let axis = q * Vector3::z();
    let side = q * Vector3::y();
    let paths = vec![
        line_through("here", y, axis, 0.05, 0.1, q),
        line_through("side", y + 0.3 * side, axis, 0.05, 0.1, q),
        line_through("other", y - 0.35 * side, axis, 0.05, 0.1, q),
    ];
    let mut l = Loop::new(q0, params(Preset::PathSwitch, true), paths, Mode::PathSwitch);
    l.step(force(Vector3::zeros()));
    let n = allocations_during(|| {
        for k in 0..8000 {
            let f = if k < 1500 { 60.0 } else { 0.0 };
            l.step(force(f * side));
        }
    });
    assert!(
        l.ctrl.signals().event_count >= 2,
        "the switch should have started and completed"
    );
    assert_eq!(n, 0, "allocations in a Path Switch run with a transition");
}
