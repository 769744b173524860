//! The drill/plywood force model: free space, stiff contact, the thrust law under a constant
//! push on a point mass standing in for the robot, breakthrough, ripple frequency, hole wall,
//! retract, determinism, validation and robustness.

use std::f64::consts::{FRAC_1_SQRT_2, PI};

use nalgebra::{Vector3, Vector6};
use pathsnap_plant::*;
use pathsnap_testutil::{allocations_during, CountingAllocator};
use proptest::prelude::*;

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

const DT: f64 = 1e-3;
const T: f64 = 0.018;

fn hole_pos() -> Vector3<f64> {
    Vector3::new(0.55, -0.30, 0.20)
}

fn axis() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -1.0)
}

fn panel() -> Panel {
    Panel::from_hole(hole_pos(), axis(), T, [0.3, 0.3]).expect("panel")
}

fn model(seed: u64) -> DrillModel {
    DrillModel::with_panels(
        DrillParams {
            seed,
            ..DrillParams::default()
        },
        &[panel()],
    )
    .expect("model")
}

fn force(w: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(w[0], w[1], w[2])
}

fn torque(w: &Vector6<f64>) -> Vector3<f64> {
    Vector3::new(w[3], w[4], w[5])
}

/// A point mass (the robot's apparent mass at the TCP) with viscous damping, pushed by a
/// constant force, integrated with semi-implicit Euler; the drill wrench is evaluated at the
/// start of each step and held (as a plant step holds its TCP wrench).
struct Sim {
    drill: DrillModel,
    axis: Vector3<f64>,
    mass: f64,
    damping: f64,
    t: f64,
    pos: Vector3<f64>,
    vel: Vector3<f64>,
}

impl Sim {
    fn new(drill: DrillModel, mass: f64, damping: f64, pos: Vector3<f64>, axis: Vector3<f64>) -> Self {
        Self {
            drill,
            axis,
            mass,
            damping,
            t: 0.0,
            pos,
            vel: Vector3::zeros(),
        }
    }

    fn step(&mut self, push: Vector3<f64>, spindle: bool) -> DrillOutput {
        let input = DrillInput::new(self.t, self.pos, self.vel, self.axis, spindle);
        let out = *self.drill.step(&input).expect("drill step");
        let f = force(&out.wrench) + push - self.damping * self.vel;
        self.vel += DT * f / self.mass;
        self.pos += DT * self.vel;
        self.t += DT;
        out
    }

    /// Depth of the tip below the front surface of `panel` [m].
    fn depth(&self, panel: &Panel) -> f64 {
        panel.local(&self.pos).2
    }
}

/// Amplitude of the discrete Fourier component of `x` (sampled at 1/DT) at `f` [Hz].
fn dft_amplitude(x: &[f64], f: f64) -> f64 {
    let (mut re, mut im) = (0.0, 0.0);
    for (k, v) in x.iter().enumerate() {
        let a = 2.0 * PI * f * k as f64 * DT;
        re += v * a.cos();
        im -= v * a.sin();
    }
    2.0 * (re * re + im * im).sqrt() / x.len() as f64
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

#[test]
fn no_force_outside_the_panel_or_before_contact() {
    let p = panel();
    let n = p.normal;
    let u = p.u_axis;
    let c = hole_pos();
    let mut m = model(1);
    let mut t = 0.0;
    let cases = [
        ("1 mm in front of the surface", c + 1e-3 * n),
        ("1 um in front of the surface", c + 1e-6 * n),
        ("on the surface", c),
        ("far in front", c + 0.5 * n),
        ("beside the panel, in its plane", c + 0.16 * u - 0.005 * n),
        ("behind the panel", c - (T + 1e-3) * n),
        ("far away", Vector3::new(-3.0, 2.0, 1.0)),
    ];
    for (what, pos) in cases {
        for spindle in [false, true] {
            for vel in [Vector3::zeros(), -0.3 * n, 50.0 * n, Vector3::new(1e3, -1e3, 1e3)] {
                let out = *m.step(&DrillInput::new(t, pos, vel, axis(), spindle)).expect("step");
                t += DT;
                assert_eq!(out.wrench, Vector6::zeros(), "{what}, spindle {spindle}, v {vel:?}");
                assert_eq!(out.state.phase, DrillPhase::Free, "{what}");
                assert_eq!(out.state.thrust, 0.0, "{what}");
            }
        }
    }
    assert!(m.holes(0).is_empty());
    // Just inside: a contact force along the outward normal, and nothing else.
    let out = *m
        .step(&DrillInput::new(t, c - 1e-4 * n, Vector3::zeros(), axis(), false))
        .expect("step");
    let f = force(&out.wrench);
    assert!((f - 3.0 * n).norm() < 1e-9, "{f:?}");
    assert_eq!(out.state.phase, DrillPhase::Contact);
}

#[test]
fn contact_without_spindle_is_stable_and_does_not_cut() {
    // 30 N on the robot's apparent mass (5 kg; also 1 kg and 10 kg), no other damping, 1 ms.
    let k = PlywoodParams::default().contact_stiffness;
    for mass in [1.0, 5.0, 10.0] {
        let p = panel();
        let start = hole_pos() + 0.5e-3 * p.normal;
        let mut sim = Sim::new(model(2), mass, 0.0, start, axis());
        sim.vel = 0.1 * axis(); // arriving at 0.1 m/s
        let push = 30.0 * axis();
        let (mut max_pen, mut late_lo, mut late_hi) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
        for i in 0..5000 {
            let out = sim.step(push, false);
            let pen = sim.depth(&p);
            max_pen = max_pen.max(pen);
            if i >= 4000 {
                late_lo = late_lo.min(pen);
                late_hi = late_hi.max(pen);
                assert_eq!(out.state.phase, DrillPhase::Contact);
            }
            assert!(out.wrench.iter().all(|x| x.is_finite()));
        }
        let static_pen = 30.0 / k;
        println!(
            "contact, {mass} kg: max penetration {:.3} mm, last second {:.5}..{:.5} mm (static {:.3} mm)",
            max_pen * 1e3,
            late_lo * 1e3,
            late_hi * 1e3,
            static_pen * 1e3
        );
        assert!(sim.drill.holes(0).is_empty(), "no spindle, no hole");
        assert!(max_pen < 4.0 * static_pen, "{mass} kg: max penetration {max_pen}");
        assert!((late_lo - static_pen).abs() < 0.01 * static_pen, "{mass} kg: {late_lo}");
        assert!((late_hi - static_pen).abs() < 0.01 * static_pen, "{mass} kg: {late_hi}");
        assert!(sim.vel.norm() < 1e-5, "{mass} kg: still moving at {}", sim.vel.norm());
    }
}

struct DrillRun {
    time_to_through: f64,
    mean_feed: f64,
    mean_cut_rate: f64,
    mean_thrust: f64,
    mean_torque: f64,
    breakthrough_start_depth: f64,
    through_tip_depth: f64,
    through_feed: f64,
    max_thrust_after: f64,
    feed_after: f64,
    phases: Vec<DrillPhase>,
}

/// Drills through `panel` with a constant push `push` [N] along `axis` on a 5 kg mass with
/// 50 Ns/m damping, starting at rest 1 mm in front of the hole.
fn drill_through(m: DrillModel, hole: Vector3<f64>, axis: Vector3<f64>, push: f64) -> DrillRun {
    let start = hole - 1e-3 * axis;
    let mut sim = Sim::new(m, 5.0, 50.0, start, axis);
    let (mut feeds, mut rates, mut thrusts, mut torques) = (vec![], vec![], vec![], vec![]);
    let mut phases: Vec<DrillPhase> = vec![];
    let mut breakthrough_start_depth = f64::NAN;
    let mut through_at = None;
    let mut through_tip_depth = f64::NAN;
    let mut through_feed = f64::NAN;
    let mut max_thrust_after = 0.0f64;
    let mut feed_after = 0.0;
    for _ in 0..20_000 {
        let out = sim.step(push * axis, true);
        let s = &out.state;
        if phases.last() != Some(&s.phase) {
            phases.push(s.phase);
        }
        if s.phase == DrillPhase::Breakthrough && breakthrough_start_depth.is_nan() {
            breakthrough_start_depth = s.hole_depth;
        }
        let depth = s.hole_depth;
        if s.phase == DrillPhase::Drilling && depth > 0.25 * T && depth < 0.7 * T {
            feeds.push(s.feed_rate);
            rates.push(s.cut_rate);
            thrusts.push(s.thrust);
            torques.push(-torque(&out.wrench).dot(&axis));
        }
        match through_at {
            None if s.through => {
                through_at = Some(sim.t);
                through_tip_depth = s.tip_depth;
                through_feed = s.feed_rate;
            }
            Some(t0) if sim.t > t0 + 0.005 && sim.t < t0 + 0.03 => {
                max_thrust_after = max_thrust_after.max(s.thrust.abs());
                feed_after = s.feed_rate;
            }
            Some(t0) if sim.t >= t0 + 0.03 => break,
            _ => {}
        }
    }
    DrillRun {
        time_to_through: through_at.unwrap_or(f64::NAN),
        mean_feed: mean(&feeds),
        mean_cut_rate: mean(&rates),
        mean_thrust: mean(&thrusts),
        mean_torque: mean(&torques),
        breakthrough_start_depth,
        through_tip_depth,
        through_feed,
        max_thrust_after,
        feed_after,
        phases,
    }
}

#[test]
fn constant_push_drills_at_the_thrust_law_feed_and_breaks_through() {
    let m = model(3);
    let tm = *m.thrust_model(0).expect("thrust model");
    let zone = PlywoodParams::default().breakthrough_zone;
    let r = drill_through(m, hole_pos(), axis(), 40.0);
    let law = tm.feed_rate(r.mean_thrust);
    let push_prediction = tm.steady_feed(40.0, 50.0);
    println!(
        "40 N push: thrust {:.2} N, feed {:.3} mm/s (cut {:.3} mm/s, {:.3} mm/rev), law {:.3} mm/s, \
         push prediction {:.3} mm/s, torque {:.3} Nm, through after {:.2} s at tip depth {:.3} mm and {:.1} mm/s, \
         breakthrough phase from {:.3} mm, thrust after <= {:.2} N, feed after {:.0} mm/s, phases {:?}",
        r.mean_thrust,
        r.mean_feed * 1e3,
        r.mean_cut_rate * 1e3,
        tm.feed_per_rev_mm(r.mean_cut_rate),
        law * 1e3,
        push_prediction * 1e3,
        r.mean_torque,
        r.time_to_through,
        r.through_tip_depth * 1e3,
        r.through_feed * 1e3,
        r.breakthrough_start_depth * 1e3,
        r.max_thrust_after,
        r.feed_after * 1e3,
        r.phases
    );
    assert!((20.0..=60.0).contains(&r.mean_thrust), "thrust {}", r.mean_thrust);
    assert!((2e-3..=8e-3).contains(&r.mean_feed), "feed {}", r.mean_feed);
    assert!(
        (r.mean_feed - law).abs() < 0.1 * law,
        "feed {} vs law {law}",
        r.mean_feed
    );
    assert!(
        (r.mean_cut_rate - law).abs() < 0.1 * law,
        "cut rate {} vs law {law}",
        r.mean_cut_rate
    );
    // The same prediction straight from the parameters: (F - F_0) / (k_f D) [mm/rev] * rpm / 60.
    let (mat, drill) = (PlywoodParams::default(), DrillParams::default());
    let f_r = (r.mean_thrust - mat.thrust_offset) / (mat.thrust_coefficient * drill.bit_diameter * 1e3);
    let by_hand = f_r * drill.spindle_speed_rpm / 60.0 * 1e-3;
    assert!(
        (r.mean_feed - by_hand).abs() < 0.1 * by_hand,
        "feed {} vs {by_hand}",
        r.mean_feed
    );
    assert!((r.mean_feed - push_prediction).abs() < 0.1 * push_prediction);
    // The reaction torque opposes the spindle and is of the order the operator feels.
    assert!((0.3..=3.0).contains(&r.mean_torque), "torque {}", r.mean_torque);
    // Approach, drilling, breakthrough: in this order, without retracting.
    assert_eq!(
        r.phases,
        vec![DrillPhase::Free, DrillPhase::Drilling, DrillPhase::Breakthrough],
        "phases"
    );
    // The thrust drops only within the breakthrough zone, the hole is through when the cut
    // reaches the thickness, with the tip ahead of the cut by no more than the elastic
    // penetration at the drilling thrust (it did not pass through solid wood uncut).
    assert!(
        r.breakthrough_start_depth >= T - zone - 1e-9,
        "{}",
        r.breakthrough_start_depth
    );
    let k_c = PlywoodParams::default().contact_stiffness;
    assert!(
        r.through_tip_depth >= T && r.through_tip_depth - T < r.mean_thrust / k_c,
        "tip at {}",
        r.through_tip_depth
    );
    assert!(
        r.max_thrust_after < 2.0,
        "thrust after breakthrough {}",
        r.max_thrust_after
    );
    // The operator's push, no longer balanced, accelerates the drill (Figure 5.7).
    assert!(r.feed_after > 10.0 * r.mean_feed, "feed after {}", r.feed_after);
}

#[test]
fn stronger_push_drills_faster_and_weak_push_does_not_cut() {
    let tm = *model(0).thrust_model(0).expect("thrust model");
    let mut last = 0.0;
    for push in [25.0, 40.0, 60.0] {
        let r = drill_through(model(4), hole_pos(), axis(), push);
        let law = tm.feed_rate(r.mean_thrust);
        println!(
            "{push} N: thrust {:.2} N, feed {:.3} mm/s, law {:.3} mm/s",
            r.mean_thrust,
            r.mean_feed * 1e3,
            law * 1e3
        );
        assert!((r.mean_feed - law).abs() < 0.1 * law);
        assert!(r.mean_feed > last);
        last = r.mean_feed;
    }
    // Below F_0 the spinning bit rubs on the surface without cutting.
    // (Placed on the surface at rest: an impact at speed would cut a little.)
    let mut sim = Sim::new(model(5), 5.0, 50.0, hole_pos(), axis());
    let mut forces = vec![];
    for i in 0..3000 {
        let out = sim.step(10.0 * axis(), true);
        assert!(out.state.cut_rate == 0.0);
        if i >= 1000 {
            assert_eq!(out.state.phase, DrillPhase::Drilling);
            forces.push(out.state.contact_force);
        }
    }
    assert_eq!(sim.drill.holes(0)[0].depth, 0.0);
    assert!((mean(&forces) - 10.0).abs() < 0.2, "{}", mean(&forces));
}

#[test]
fn stopped_spindle_rests_on_the_bottom_of_the_hole() {
    let p = panel();
    let mut sim = Sim::new(model(6), 5.0, 50.0, hole_pos() - 1e-3 * axis(), axis());
    while sim.drill.output().state.hole_depth < 8e-3 {
        sim.step(40.0 * axis(), true);
        assert!(sim.t < 10.0, "never reached 8 mm");
    }
    let depth = sim.drill.holes(0)[0].depth;
    let mut last = sim.drill.output().state;
    for _ in 0..3000 {
        last = sim.step(40.0 * axis(), false).state;
    }
    println!(
        "spindle stopped at {:.3} mm: tip at {:.3} mm, penetration {:.3} mm, force {:.2} N",
        depth * 1e3,
        sim.depth(&p) * 1e3,
        last.penetration * 1e3,
        last.contact_force
    );
    assert_eq!(sim.drill.holes(0)[0].depth, depth, "no cutting without the spindle");
    assert_eq!(last.phase, DrillPhase::Contact);
    assert!((last.contact_force - 40.0).abs() < 0.1);
    assert!((last.penetration - 40.0 / 3e4).abs() < 0.05e-3);
    assert!(last.torque == 0.0 && torque(&sim.drill.output().wrench).norm() < 1e-9);
}

#[test]
fn thrust_ripple_and_lateral_force_are_at_the_spindle_frequency() {
    let params = DrillParams::default();
    let f_s = params.spindle_frequency();
    let mut sim = Sim::new(model(7), 5.0, 50.0, hole_pos() - 1e-3 * axis(), axis());
    let (mut thrust, mut lateral) = (vec![], vec![]);
    loop {
        let out = sim.step(40.0 * axis(), true);
        let s = out.state;
        if s.hole_depth > 4e-3 {
            thrust.push(s.thrust);
            lateral.push(out.wrench[0]);
        }
        if thrust.len() == 2000 {
            break;
        }
        assert!(sim.t < 10.0);
    }
    let mean_thrust = mean(&thrust);
    let centred: Vec<f64> = thrust.iter().map(|x| x - mean_thrust).collect();
    let freqs: Vec<f64> = (4..=400).map(|k| k as f64 * 0.25).collect();
    let peak = |x: &[f64]| {
        freqs
            .iter()
            .map(|&f| (f, dft_amplitude(x, f)))
            .fold((0.0, 0.0), |best, c| if c.1 > best.1 { c } else { best })
    };
    let (f_peak, a_peak) = peak(&centred);
    let a_2x = dft_amplitude(&centred, 2.0 * f_s);
    let (f_lat, a_lat) = peak(&lateral);
    println!(
        "spindle {f_s:.3} Hz: thrust ripple peak {f_peak:.2} Hz, {a_peak:.2} N ({:.1} % of {mean_thrust:.1} N), \
         2x {a_2x:.2} N; lateral peak {f_lat:.2} Hz, {a_lat:.2} N",
        100.0 * a_peak / mean_thrust
    );
    assert!((f_peak - f_s).abs() <= 0.25, "thrust ripple at {f_peak} Hz");
    assert!((f_lat - f_s).abs() <= 0.25, "lateral force at {f_lat} Hz");
    assert!(a_peak > 0.08 * mean_thrust && a_peak < 0.3 * mean_thrust, "{a_peak}");
    assert!(a_2x < a_peak && a_2x > 0.02 * mean_thrust, "{a_2x}");
    assert!((2.0..=5.0).contains(&a_lat), "{a_lat}");
}

fn run_scenario(seed: u64) -> Vec<DrillOutput> {
    let mut sim = Sim::new(model(seed), 5.0, 50.0, hole_pos() - 2e-3 * axis(), axis());
    let mut out = Vec::with_capacity(6000);
    for i in 0..6000 {
        let push = if i < 5000 { 40.0 } else { -15.0 };
        out.push(sim.step(push * axis() + Vector3::new(2.0, 0.0, 0.0), i < 5000));
    }
    out
}

#[test]
fn seeded_runs_are_deterministic() {
    let (a, b, c) = (run_scenario(11), run_scenario(11), run_scenario(12));
    assert_eq!(a, b);
    assert_ne!(a, c);
    // Reset restarts the same stream.
    let mut m = model(11);
    let input = DrillInput::new(0.0, hole_pos() + 1e-4 * axis(), Vector3::zeros(), axis(), true);
    let first = *m.step(&input).expect("step");
    m.reset();
    assert_eq!(*m.step(&input).expect("step"), first);
}

#[test]
fn retracting_feels_only_the_hole_drag() {
    let p = panel();
    let mut sim = Sim::new(model(8), 5.0, 50.0, hole_pos() - 1e-3 * axis(), axis());
    while !sim.drill.output().state.through {
        sim.step(40.0 * axis(), true);
        assert!(sim.t < 10.0);
    }
    // Keep pushing until the tip is 10 mm past the back surface, then pull back at 15 N.
    while sim.depth(&p) < T + 0.01 {
        sim.step(40.0 * axis(), true);
    }
    let drag_max = PlywoodParams::default().hole_friction * T;
    let mut saw_retract = false;
    for _ in 0..3000 {
        let out = sim.step(-15.0 * axis(), true);
        let f = force(&out.wrench);
        if out.state.phase == DrillPhase::Retracting {
            saw_retract = true;
            // Drag into the panel (against the motion), no thrust.
            assert!(f.dot(&axis()) <= drag_max + 1e-9 && f.dot(&axis()) >= 0.0, "{f:?}");
            assert!(out.state.contact_force == 0.0);
        }
        if sim.depth(&p) < -0.01 {
            assert_eq!(out.state.phase, DrillPhase::Free);
            assert_eq!(out.wrench, Vector6::zeros());
            break;
        }
    }
    assert!(saw_retract);
    assert!(sim.depth(&p) < -0.01, "never left the hole");
}

#[test]
fn hole_wall_holds_the_bit_laterally() {
    let p = panel();
    let mut sim = Sim::new(model(9), 5.0, 50.0, hole_pos() - 1e-3 * axis(), axis());
    while !sim.drill.output().state.through {
        sim.step(40.0 * axis(), true);
        assert!(sim.t < 10.0);
    }
    while sim.depth(&p) < T + 0.005 {
        sim.step(40.0 * axis(), false);
    }
    // Spindle off, tip 5 mm past the back: the axial drag stops the axial motion when the
    // push is removed; a lateral 10 N push is held by the wall.
    let k_wall = PlywoodParams::default().wall_stiffness * T;
    let lateral = 10.0 * p.u_axis;
    let entry = sim.drill.holes(0)[0].entry;
    let offset = |pos: &Vector3<f64>| {
        let r = pos - entry;
        r - r.dot(&axis()) * axis()
    };
    let mut max_off = 0.0f64;
    for _ in 0..3000 {
        sim.step(lateral, false);
        max_off = max_off.max(offset(&sim.pos).norm());
    }
    let off = offset(&sim.pos).dot(&p.u_axis);
    println!(
        "wall: offset {:.4} mm (static {:.4} mm), max {:.4} mm",
        off * 1e3,
        10.0 / k_wall * 1e3,
        max_off * 1e3
    );
    assert!((off - 10.0 / k_wall).abs() < 0.02 * 10.0 / k_wall, "{off}");
    assert!(max_off < 3.0 * 10.0 / k_wall);
    assert_eq!(sim.drill.output().state.phase, DrillPhase::Breakthrough);
}

#[test]
fn every_reference_cell_panel_can_be_drilled_through() {
    let s = FRAC_1_SQRT_2;
    let cell = [
        (Vector3::new(0.55, -0.30, 0.20), Vector3::new(0.0, 0.0, -1.0)),
        (Vector3::new(0.70, 0.05, 0.60), Vector3::new(s, 0.0, -s)),
        (Vector3::new(0.70, 0.35, 0.45), Vector3::new(0.0, 1.0, 0.0)),
    ];
    for (i, (hole, axis)) in cell.iter().enumerate() {
        let m = DrillModel::new(&DrillConfig::default()).expect("default config");
        let r = drill_through(m, *hole, *axis, 40.0);
        println!(
            "panel {}: through after {:.2} s, thrust {:.1} N, feed {:.2} mm/s",
            i + 1,
            r.time_to_through,
            r.mean_thrust,
            r.mean_feed * 1e3
        );
        assert!(r.time_to_through > 1.0 && r.time_to_through < 10.0);
        assert_eq!(
            r.phases,
            vec![DrillPhase::Free, DrillPhase::Drilling, DrillPhase::Breakthrough]
        );
    }
}

type DrillCase = (&'static str, fn(&mut DrillParams));
type MaterialCase = (&'static str, fn(&mut PlywoodParams));

#[test]
fn validation_errors_name_the_field() {
    fn field(e: PlantError) -> String {
        match e {
            PlantError::Invalid { field, .. } => field,
            other => panic!("unexpected {other}"),
        }
    }
    let drill_cases: [DrillCase; 9] = [
        ("drill.bit_diameter", |p| p.bit_diameter = 0.0),
        ("drill.spindle_speed_rpm", |p| p.spindle_speed_rpm = f64::NAN),
        ("drill.ripple_1x", |p| p.ripple_1x = -0.1),
        ("drill.ripple_2x", |p| p.ripple_2x = 0.9),
        ("drill.noise_std", |p| p.noise_std = 1.0),
        ("drill.lateral_ratio", |p| p.lateral_ratio = f64::INFINITY),
        ("drill.max_force", |p| p.max_force = 0.0),
        ("drill.max_torque", |p| p.max_torque = 1e9),
        ("drill.bit_diameter", |p| p.bit_diameter = 0.5),
    ];
    for (name, f) in drill_cases {
        let mut p = DrillParams::default();
        f(&mut p);
        let e = DrillModel::with_panels(p, &[panel()]).expect_err(name);
        assert!(e.to_string().contains("allowed"), "{e}");
        assert_eq!(field(e), name);
    }
    let material_cases: [MaterialCase; 10] = [
        ("thrust_coefficient", |m| m.thrust_coefficient = 0.0),
        ("thrust_offset", |m| m.thrust_offset = 0.0),
        ("specific_cutting_energy", |m| m.specific_cutting_energy = -1.0),
        ("torque_offset", |m| m.torque_offset = 100.0),
        ("breakthrough_zone", |m| m.breakthrough_zone = 0.0),
        ("contact_stiffness", |m| m.contact_stiffness = 1.0),
        ("contact_damping", |m| m.contact_damping = -1.0),
        ("wall_stiffness", |m| m.wall_stiffness = f64::NAN),
        ("wall_damping", |m| m.wall_damping = -1.0),
        ("hole_friction", |m| m.hole_friction = 1e6),
    ];
    for (name, f) in material_cases {
        let mut m = PlywoodParams::default();
        f(&mut m);
        assert_eq!(field(m.validate().expect_err(name)), format!("material.{name}"));
        let e = Panel::new(hole_pos(), -axis(), Vector3::x(), [0.3, 0.3], T, m).expect_err(name);
        assert_eq!(field(e), format!("panel.material.{name}"));
        let config = DrillConfig {
            drill: DrillParams::default(),
            panels: vec![panel(), panel().with_material(m)],
        };
        assert_eq!(
            field(DrillModel::new(&config).expect_err(name)),
            format!("panels[1].material.{name}")
        );
    }
    for bad in [0.5e-3, 0.15, f64::NAN, -0.018] {
        let e = Panel::from_hole(hole_pos(), axis(), bad, [0.3, 0.3]).expect_err("thickness");
        assert_eq!(field(e), "panel.thickness");
    }
    for (size, name) in [([0.0, 0.3], "panel.width"), ([0.3, 10.0], "panel.height")] {
        assert_eq!(
            field(Panel::from_hole(hole_pos(), axis(), T, size).expect_err(name)),
            name
        );
    }
    assert_eq!(
        field(Panel::from_hole(hole_pos(), Vector3::zeros(), T, [0.3, 0.3]).expect_err("axis")),
        "panel.normal"
    );
    assert_eq!(
        field(
            Panel::new(
                hole_pos(),
                Vector3::z(),
                Vector3::z(),
                [0.3, 0.3],
                T,
                PlywoodParams::default()
            )
            .expect_err("u")
        ),
        "panel.u_axis"
    );
    // The breakthrough zone cannot exceed a thin panel.
    let thin = Panel::from_hole(hole_pos(), axis(), 2e-3, [0.3, 0.3])
        .expect("thin panel")
        .with_material(PlywoodParams {
            breakthrough_zone: 3e-3,
            ..PlywoodParams::default()
        });
    assert_eq!(
        field(thin.validate().expect_err("zone")),
        "panel.material.breakthrough_zone"
    );
    let mut bad = panel();
    bad.normal = Vector3::new(0.0, 0.0, 2.0);
    assert_eq!(field(bad.validate().expect_err("normal")), "panel.normal");
    // Bad inputs name the input field and leave the model unchanged.
    let mut m = model(0);
    let ok = DrillInput::new(1.0, hole_pos(), Vector3::zeros(), axis(), false);
    m.step(&ok).expect("step");
    let before = *m.output();
    let mut nan = ok;
    nan.tip_pos.y = f64::NAN;
    assert_eq!(field(m.step(&nan).expect_err("nan")), "input.tip_pos[1]");
    let mut zero_axis = ok;
    zero_axis.axis = Vector3::zeros();
    assert_eq!(field(m.step(&zero_axis).expect_err("axis")), "input.axis");
    let mut back = ok;
    back.t = 0.5;
    assert_eq!(field(m.step(&back).expect_err("time")), "input.t");
    assert_eq!(*m.output(), before);
}

#[test]
fn configuration_serde_defaults_and_unknown_fields() {
    let c: DrillConfig = serde_json::from_str("{}").expect("empty config");
    assert_eq!(c, DrillConfig::default());
    assert_eq!(c.panels.len(), 3);
    c.validate().expect("default config is valid");
    let json = serde_json::to_string(&c).expect("serialise");
    let back: DrillConfig = serde_json::from_str(&json).expect("round trip");
    assert_eq!(back, c);
    let d: DrillParams = serde_json::from_str(r#"{"bit_diameter": 0.006}"#).expect("partial");
    assert_eq!(d.bit_diameter, 0.006);
    assert_eq!(d.spindle_speed_rpm, 1400.0);
    assert!(serde_json::from_str::<DrillParams>(r#"{"bit_diameterr": 0.006}"#).is_err());
    assert!(serde_json::from_str::<PlywoodParams>(r#"{"stiffness": 1}"#).is_err());
    assert!(serde_json::from_str::<DrillConfig>(r#"{"drill": {}, "panel": []}"#).is_err());
    let p: Panel = serde_json::from_str(
        r#"{"center": [0.5, 0, 0.2], "normal": [0, 0, 1], "u_axis": [1, 0, 0],
            "width": 0.3, "height": 0.3, "thickness": 0.015}"#,
    )
    .expect("panel without material");
    assert_eq!(p.material, PlywoodParams::default());
    p.validate().expect("valid");
    assert!(serde_json::from_str::<Panel>(
        r#"{"center": [0.5, 0, 0.2], "normal": [0, 0, 1], "u_axis": [1, 0, 0],
            "width": 0.3, "height": 0.3, "thickness": 0.015, "colour": "birch"}"#,
    )
    .is_err());
}

#[test]
fn drill_steps_allocate_nothing() {
    let mut m = DrillModel::new(&DrillConfig::default()).expect("model");
    let hole = hole_pos();
    let n = allocations_during(|| {
        let mut acc = 0.0;
        for k in 0..10_000 {
            let t = k as f64 * DT;
            // Approach, drill, break through, retract, while wobbling sideways.
            let depth = if k < 8000 {
                -0.002 + t * 0.004
            } else {
                0.03 - (t - 8.0) * 0.02
            };
            let pos = hole + depth * axis() + Vector3::new((t * 7.0).sin() * 1e-4, 0.0, 0.0);
            let input = DrillInput::new(t, pos, Vector3::new(0.0, 0.0, -0.004), axis(), k < 8000);
            acc += m.step(&input).map(|o| o.wrench[2]).unwrap_or(f64::NAN);
        }
        acc
    });
    assert_eq!(n, 0, "allocations in 10,000 drill steps");
    assert!(m.holes(0)[0].through);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]
    #[test]
    fn outputs_are_finite_for_any_input(
        steps in proptest::collection::vec(
            (
                -0.2f64..0.2, -0.05f64..0.05, prop_oneof![Just(0.0), -1e6f64..1e6], -1e3f64..1e3,
                prop_oneof![Just(1e-3), 0.0f64..2.0, Just(1e6)], any::<bool>(), -1.0f64..1.0,
            ),
            1..40,
        )
    ) {
        let mut m = model(13);
        let mut t = 0.0;
        for (lat, depth, far, vel, dt, spindle, tilt) in steps {
            t += dt;
            let pos = hole_pos() + Vector3::new(lat, 0.3 * lat, 0.0) + (depth + far) * axis();
            let v = Vector3::new(vel, -vel, vel * 1e3);
            let a = axis() + Vector3::new(tilt, 0.0, 0.0);
            let input = DrillInput {
                t,
                tip_pos: pos,
                tip_vel: v,
                tip_ang_vel: Vector3::new(vel, 0.0, -vel),
                axis: a,
                spindle_on: spindle,
            };
            let out = *m.step(&input).expect("finite input");
            let s = out.state;
            prop_assert!(out.wrench.iter().all(|x| x.is_finite()), "{:?}", out.wrench);
            prop_assert!(force(&out.wrench).norm() <= m.params().max_force * (1.0 + 1e-12));
            prop_assert!(torque(&out.wrench).norm() <= m.params().max_torque * (1.0 + 1e-12));
            for x in [s.hole_depth, s.tip_depth, s.penetration, s.feed_rate, s.cut_rate, s.feed_per_rev,
                      s.thrust, s.contact_force, s.torque, s.breakthrough_factor, s.spindle_angle] {
                prop_assert!(x.is_finite());
            }
            for h in m.holes(0) {
                prop_assert!(h.depth >= 0.0 && h.depth <= h.through_length);
            }
        }
    }
}

#[test]
fn iiwa_plant_pushing_the_drill_into_panel_1_is_stable_and_drills_through() {
    use nalgebra::{SVector, UnitQuaternion};
    use pathsnap_models::{iiwa14, tcp_jacobian, Data, InertiaSet, ToolKind};
    // The reference cell's joints 4 cm before hole 1 (docs/cell.md), the drill on the
    // flange, RK4 at 1 ms with the robot's own gravity compensation. A minimal stand-in for
    // the path controller: lateral spring-damper to the drilling line, orientation hold,
    // axial damping, plus the operator's push along the axis.
    let q0 = SVector::<f64, 7>::from([-27.4f64, 38.7, -1.9, -75.8, 1.3, 65.5, -29.5].map(f64::to_radians));
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let config = PlantConfig {
        internal_gravity_compensation: true,
        viscous_friction: SVector::repeat(0.5),
        ..PlantConfig::default()
    };
    let mut plant = Plant::new(model.clone(), config, PlantState::at_rest(q0)).expect("plant");
    let mut data = Data::new(&model);
    let out0 = *plant.output();
    let a = out0.tcp_rot.column(2).into_owned();
    assert!((a - axis()).norm() < 0.01 && (out0.tcp_pos - (hole_pos() - 0.04 * a)).norm() < 0.01);
    let rot0 = UnitQuaternion::from_matrix(&out0.tcp_rot);
    let mut drill = DrillModel::new(&DrillConfig::default()).expect("drill");
    let p = reference_cell_panels()[0];
    let (mut max_pen_off, mut phases) = (0.0f64, vec![]);
    let (mut settled_lo, mut settled_hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut through_at = None;
    for k in 0..12_000 {
        let t = k as f64 * DT;
        let o = *plant.output();
        let spindle = t >= 2.0;
        let dw = *drill
            .step(&DrillInput::from_tcp(t, &o.tcp_pos, &o.tcp_rot, &o.tcp_twist, spindle))
            .expect("drill");
        if phases.last() != Some(&dw.state.phase) {
            phases.push(dw.state.phase);
        }
        let depth = p.local(&o.tcp_pos).2;
        if !spindle {
            max_pen_off = max_pen_off.max(depth);
            if t >= 1.5 {
                settled_lo = settled_lo.min(depth);
                settled_hi = settled_hi.max(depth);
            }
        }
        if dw.state.through && through_at.is_none() {
            through_at = Some(t);
        }
        if through_at.is_some_and(|t0| t > t0 + 0.02) {
            break;
        }
        let v = Vector3::new(o.tcp_twist[0], o.tcp_twist[1], o.tcp_twist[2]);
        let w = Vector3::new(o.tcp_twist[3], o.tcp_twist[4], o.tcp_twist[5]);
        let r = o.tcp_pos - hole_pos();
        let lat = r - r.dot(&axis()) * axis();
        let v_ax = v.dot(&axis()) * axis();
        let f = 40.0 * axis() - 500.0 * lat - 100.0 * (v - v_ax) - 200.0 * v_ax;
        let rot_err = (rot0 * UnitQuaternion::from_matrix(&o.tcp_rot).inverse()).scaled_axis();
        let m = 50.0 * rot_err - 5.0 * w;
        let j = *tcp_jacobian(&model, &mut data, &plant.state().q);
        let tau = j.transpose() * Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z);
        let input = PlantInput {
            tau,
            tcp_wrench: dw.wrench,
            ..PlantInput::default()
        };
        plant.step(DT, &input).expect("plant step");
    }
    println!(
        "iiwa: depth with the spindle off: max {:.3} mm, settled {:.4}..{:.4} mm; through at {:?} s, \
         phases {phases:?}",
        max_pen_off * 1e3,
        settled_lo * 1e3,
        settled_hi * 1e3,
        through_at
    );
    let k_c = PlywoodParams::default().contact_stiffness;
    assert!(max_pen_off < 3e-3, "{max_pen_off}");
    assert!((settled_lo - 40.0 / k_c).abs() < 0.05e-3 && (settled_hi - 40.0 / k_c).abs() < 0.05e-3);
    let through_at = through_at.expect("never broke through");
    assert!(through_at > 3.0 && through_at < 12.0);
    assert!(phases.contains(&DrillPhase::Drilling) && phases.ends_with(&[DrillPhase::Breakthrough]));
}
