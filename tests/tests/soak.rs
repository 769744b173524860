//! Soak tests: random use of the cell by a random operator who also changes the controller's
//! mode, preset, gains and feedback at random moments (`pathsnap_sim::soak`). Whatever the
//! sequence, the cell must run without an error, with finite torques, with no per-step torque
//! change beyond what the operator's own wrench accounts for plus 2 Nm, and with every joint at
//! least 1 deg from its limits. The run is deterministic: proptest draws the sequences from a
//! fixed seed, the cell's noise from the drawn seed.

use pathsnap_sim::soak::{apply, Action, SoakStats, GAINS, MODES};
use pathsnap_sim::{Cell, CellConfig};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

fn v3(m: f64) -> impl Strategy<Value = [f64; 3]> {
    proptest::array::uniform3(-m..m)
}

fn action() -> impl Strategy<Value = Action> {
    prop_oneof![
        // Guiding speeds: a minimum-jerk move of length L over T peaks at 1.875 L / T; the
        // operator guides at up to 0.5 m/s and 1 rad/s (collaborative hand-guiding speeds;
        // faster yanks are a finding of the README, not of this test).
        3 => (v3(0.15), 0.3..3.0f64).prop_map(|(delta, secs)| {
            let l = (delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2]).sqrt();
            Action::Move { delta, secs: secs.max(1.875 * l / 0.5) }
        }),
        1 => (v3(30.0), 0.3..3.0f64).prop_map(|(deg, secs)| {
            let a = (deg[0] * deg[0] + deg[1] * deg[1] + deg[2] * deg[2]).sqrt().to_radians();
            Action::Turn { deg, secs: secs.max(1.875 * a / 1.0) }
        }),
        2 => (v3(35.0), 0.1..1.5, 0.0..2.0, 0.1..1.5)
            .prop_map(|(force, ramp, hold, down)| Action::Push { force, ramp, hold, down }),
        1 => (v3(3.0), 0.1..1.0, 0.0..1.5, 0.1..1.0)
            .prop_map(|(torque, ramp, hold, down)| Action::Twist { torque, ramp, hold, down }),
        1 => (v3(12.0), 1.0..20.0, 0.3..2.0).prop_map(|(amp, hz, secs)| Action::Vibrate { amp, hz, secs }),
        1 => Just(Action::Grab),
        1 => Just(Action::Release),
        1 => any::<bool>().prop_map(Action::Brace),
        1 => (0..MODES.len(), 0..3usize, 0..3usize).prop_map(|(mode, path, preset)| Action::Configure { mode, path, preset }),
        1 => (0..MODES.len(), 0..3usize).prop_map(|(mode, path)| Action::ModeOnly { mode, path }),
        1 => (0..3usize).prop_map(|preset| Action::PresetOnly { preset }),
        1 => (0..GAINS.len(), 0.5..2.0).prop_map(|(which, scale)| Action::Gain { which, scale }),
        1 => any::<bool>().prop_map(Action::Feedback),
        1 => (0.2..2.0).prop_map(|secs| Action::Wait { secs }),
    ]
}

/// The per-step torque change allowed beyond the operator's own share [Nm] (the smoothness
/// requirement's 2 Nm). Not a proven bound: the operator's share (`SoakStats::feedthrough`,
/// `SoakStats::damper_response`) is derived, the rest is what the law's own steepness gives at
/// guiding speeds; faster yanks out of a Snap-In tube exceed it (README).
const EXCESS_STEP: f64 = 2.0;

fn soak(seed: u64, start_hole: usize, actions: &[Action]) -> Result<SoakStats, TestCaseError> {
    let config = CellConfig {
        seed,
        panels: Vec::new(),
        q0: pathsnap_sim::reference::q_before_hole(start_hole).unwrap_or(CellConfig::default().q0),
        ..CellConfig::default()
    };
    let mut cell = Cell::new(config).map_err(|e| TestCaseError::fail(e.to_string()))?;
    let mut stats = SoakStats::new();
    let mut last = None;
    for a in actions {
        apply(&mut cell, a, 0.2, &mut stats, &mut last)
            .map_err(|e| TestCaseError::fail(format!("t = {:.3} s after {a:?}: {e}", cell.t())))?;
    }
    Ok(stats)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 64,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x5041_5448_534e_4150),
        ..ProptestConfig::default()
    })]

    #[test]
    fn random_use_never_errs_jerks_or_reaches_a_joint_limit(
        seed in 0u64..1_000_000,
        start_hole in 0usize..3,
        actions in proptest::collection::vec(action(), 6..14),
    ) {
        let stats = soak(seed, start_hole, &actions)?;
        prop_assert!(
            stats.max_excess_step <= EXCESS_STEP,
            "per-step torque change {:.3} Nm beyond the operator's share at t = {:.3} s (largest step {:.3} Nm)",
            stats.max_excess_step, stats.worst_t, stats.max_torque_step
        );
        prop_assert!(
            stats.min_joint_margin_deg >= 1.0,
            "a joint came within {:.2} deg of its limit", stats.min_joint_margin_deg
        );
    }
}
