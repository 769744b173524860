//! FMU in the loop: the compiled `libpathsnap_fmus.so`, loaded with dlopen and driven
//! through its C functions, against the native `pathsnap_plant::Plant` stepped the same way.

mod support;

use nalgebra::{SVector, Vector6};
use pathsnap_fmu::ModelSpec;
use pathsnap_fmus::plant::{DEFAULT_Q0, TICK};
use pathsnap_fmus::PlantFmu;
use pathsnap_models::{iiwa14, spatial::quat_wxyz, InertiaSet, ToolKind};
use pathsnap_plant::{Plant, PlantConfig, PlantInput, PlantOutput, PlantState, SensorNoise};
use support::{Instance, Library, DISCARD, ERROR, OK};

type V7 = SVector<f64, 7>;

struct Vrs {
    q: Vec<u32>,
    dq: Vec<u32>,
    tau: Vec<u32>,
    f_ext: Vec<u32>,
    tau_ext: Vec<u32>,
    tcp_pos: Vec<u32>,
    tcp_quat: Vec<u32>,
    tcp_twist: Vec<u32>,
    tau_applied: Vec<u32>,
    spec: ModelSpec,
}

impl Vrs {
    fn new() -> Vrs {
        let spec = ModelSpec::of::<PlantFmu>().expect("valid plant FMU");
        let arr = |name: &str, n: usize| -> Vec<u32> {
            (1..=n)
                .map(|i| {
                    spec.vr_of(&format!("{name}[{i}]"))
                        .unwrap_or_else(|| panic!("{name}[{i}]"))
                })
                .collect()
        };
        Vrs {
            q: arr("q", 7),
            dq: arr("dq", 7),
            tau: arr("tau", 7),
            f_ext: arr("f_ext", 6),
            tau_ext: arr("tau_ext", 7),
            tcp_pos: arr("tcp_pos", 3),
            tcp_quat: arr("tcp_quat", 4),
            tcp_twist: arr("tcp_twist", 6),
            tau_applied: arr("tau_applied", 7),
            spec,
        }
    }
    fn vr(&self, name: &str) -> u32 {
        self.spec.vr_of(name).unwrap_or_else(|| panic!("no variable {name}"))
    }
    /// The GUID as written in the FMU's modelDescription.xml.
    fn guid(&self) -> String {
        let xml = self.spec.model_description_xml();
        let start = xml.find("guid=\"").expect("guid attribute") + 6;
        let len = xml[start..].find('"').expect("closing quote");
        let guid = xml[start..start + len].to_string();
        assert_eq!(guid, self.spec.guid());
        guid
    }
}

fn native(noise: SensorNoise) -> Plant<7> {
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let config = PlantConfig {
        sensor_noise: noise,
        ..PlantConfig::default()
    };
    Plant::new(model, config, PlantState::at_rest(V7::from(DEFAULT_Q0))).expect("plant")
}

fn input_at(k: usize, with_inputs: bool) -> PlantInput<7> {
    if !with_inputs {
        return PlantInput::default();
    }
    let t = k as f64 * TICK;
    let tau = V7::from_fn(|i, _| 5.0 * (2.0 * std::f64::consts::PI * t + i as f64).sin());
    PlantInput {
        tau,
        tcp_wrench: Vector6::new(10.0, -5.0, 20.0 * t, 1.0, 0.5, -0.2),
        ..PlantInput::default()
    }
}

/// Every output the FMU reports, from the native plant.
fn native_outputs(o: &PlantOutput<7>) -> Vec<f64> {
    let mut v = Vec::new();
    v.extend_from_slice(o.q.as_slice());
    v.extend_from_slice(o.qd.as_slice());
    v.extend_from_slice(o.tau_ext.as_slice());
    v.extend_from_slice(o.tcp_pos.as_slice());
    v.extend_from_slice(&quat_wxyz(&o.tcp_rot));
    v.extend_from_slice(o.tcp_twist.as_slice());
    v.extend_from_slice(o.tau_applied.as_slice());
    v
}

fn fmu_outputs(f: &Instance<'_>, vrs: &Vrs) -> Vec<f64> {
    let all: Vec<u32> = [
        &vrs.q,
        &vrs.dq,
        &vrs.tau_ext,
        &vrs.tcp_pos,
        &vrs.tcp_quat,
        &vrs.tcp_twist,
        &vrs.tau_applied,
    ]
    .into_iter()
    .flatten()
    .copied()
    .collect();
    f.get_reals(&all)
}

fn initialized<'a>(lib: &'a Library, vrs: &Vrs, noise: Option<SensorNoise>) -> Instance<'a> {
    let f = Instance::new(lib, &vrs.guid(), false);
    assert_eq!(f.setup(0.0), OK);
    if let Some(n) = noise {
        assert_eq!(
            f.set_integer(vrs.vr("noise_seed"), i32::try_from(n.seed).expect("seed")),
            OK
        );
        let stds = [
            vrs.vr("q_noise_std"),
            vrs.vr("dq_noise_std"),
            vrs.vr("tau_ext_noise_std"),
        ];
        assert_eq!(f.set_reals(&stds, &[n.q_std, n.qd_std, n.tau_ext_std]), OK);
    }
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK, "{}", f.log.dump());
    f
}

fn set_input(f: &Instance<'_>, vrs: &Vrs, u: &PlantInput<7>) {
    assert_eq!(f.set_reals(&vrs.tau, u.tau.as_slice()), OK);
    assert_eq!(f.set_reals(&vrs.f_ext, u.tcp_wrench.as_slice()), OK);
}

/// Steps FMU and native plant side by side for `steps` ticks (one tick per fmi2DoStep);
/// returns the largest deviation of q and of all outputs.
fn compare(steps: usize, with_inputs: bool, noise: Option<SensorNoise>) -> (f64, f64) {
    let lib = Library::load();
    let vrs = Vrs::new();
    let f = initialized(&lib, &vrs, noise);
    let mut plant = native(noise.unwrap_or_default());
    let max_dev = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    let (mut dev_q, mut dev_all) = (0.0f64, 0.0f64);
    let mut check = |fmu: Vec<f64>, nat: Vec<f64>, k: usize| {
        assert_eq!(fmu.len(), nat.len());
        assert!(fmu.iter().all(|x| x.is_finite()), "non-finite FMU output at tick {k}");
        dev_q = dev_q.max(max_dev(&fmu[..7], &nat[..7]));
        dev_all = dev_all.max(max_dev(&fmu, &nat));
    };
    check(fmu_outputs(&f, &vrs), native_outputs(plant.output()), 0);
    for k in 0..steps {
        let u = input_at(k, with_inputs);
        set_input(&f, &vrs, &u);
        assert_eq!(f.do_step(k as f64 * TICK, TICK), OK, "{}", f.log.dump());
        let nat = native_outputs(plant.step(TICK, &u).expect("native step"));
        check(fmu_outputs(&f, &vrs), nat, k + 1);
    }
    assert_eq!(f.terminate(), OK);
    (dev_q, dev_all)
}

#[test]
fn free_fall_matches_the_native_plant_bit_for_bit() {
    let (dev_q, dev_all) = compare(2000, false, None);
    eprintln!("tau = 0, 2 s at 1 ms: max |q_fmu - q_native| = {dev_q:e}, all outputs {dev_all:e}");
    assert!(dev_q <= 1e-12, "q deviates by {dev_q:e}");
    assert_eq!(dev_all, 0.0, "the FMU should be bit-identical to the native plant");
}

#[test]
fn torques_and_wrench_reach_the_plant_unchanged() {
    let (dev_q, dev_all) = compare(1000, true, None);
    eprintln!("with tau(t), f_ext(t), 1 s: max deviation q {dev_q:e}, all outputs {dev_all:e}");
    assert_eq!(dev_all, 0.0);
}

fn noise() -> SensorNoise {
    SensorNoise {
        seed: 7,
        q_std: 1e-4,
        qd_std: 1e-3,
        tau_ext_std: 0.05,
        tau_std: 0.0,
    }
}

#[test]
fn sensor_noise_is_the_native_plants_stream() {
    let (_, dev_all) = compare(300, true, Some(noise()));
    assert_eq!(
        dev_all, 0.0,
        "noisy outputs differ from Plant with the same SensorNoise"
    );
}

#[test]
fn fmu_state_restores_bit_for_bit_also_into_a_fresh_instance() {
    let lib = Library::load();
    let vrs = Vrs::new();
    let f = initialized(&lib, &vrs, Some(noise()));
    let mut k = 0usize;
    let run = |f: &Instance<'_>, k: &mut usize, n: usize| -> Vec<Vec<f64>> {
        (0..n)
            .map(|_| {
                set_input(f, &vrs, &input_at(*k, true));
                assert_eq!(f.do_step(*k as f64 * TICK, TICK), OK, "{}", f.log.dump());
                *k += 1;
                fmu_outputs(f, &vrs)
            })
            .collect()
    };
    run(&f, &mut k, 500);
    let at_save = fmu_outputs(&f, &vrs);
    let saved = f.save();
    let k_saved = k;
    let first = run(&f, &mut k, 200);

    // Back in the same instance.
    assert_eq!(f.restore(&saved), OK, "{}", f.log.dump());
    assert_eq!(fmu_outputs(&f, &vrs), at_save);
    k = k_saved;
    let again = run(&f, &mut k, 200);
    assert_eq!(first, again, "restored run differs");

    // In a new instance that was only instantiated.
    let g = Instance::new(&lib, &vrs.guid(), false);
    assert_eq!(g.restore(&saved), OK, "{}", g.log.dump());
    k = k_saved;
    let fresh = run(&g, &mut k, 200);
    assert_eq!(first, fresh, "run restored into a fresh instance differs");
}

#[test]
fn bad_tool_fails_initialization_naming_it() {
    let lib = Library::load();
    let vrs = Vrs::new();
    let f = Instance::new(&lib, &vrs.guid(), false);
    assert_eq!(
        f.set_string(vrs.vr("tool"), "hammer"),
        OK,
        "validated at initialization"
    );
    assert_eq!(f.enter_init(), OK, "still correctable in initialization mode");
    assert_eq!(f.exit_init(), ERROR);
    assert!(
        f.log
            .has(ERROR, &["fmi2ExitInitializationMode", "tool", "hammer", "drill"]),
        "{}",
        f.log.dump()
    );

    // Corrected in initialization mode, it initializes.
    let g = Instance::new(&lib, &vrs.guid(), false);
    assert_eq!(g.set_string(vrs.vr("tool"), "hammer"), OK);
    assert_eq!(g.enter_init(), OK);
    assert_eq!(g.set_string(vrs.vr("tool"), "none"), OK);
    assert_eq!(g.exit_init(), OK, "{}", g.log.dump());
}

#[test]
fn non_finite_torque_is_rejected_and_changes_nothing() {
    let lib = Library::load();
    let vrs = Vrs::new();
    let f = initialized(&lib, &vrs, None);
    assert_eq!(f.set_reals(&vrs.tau[..1], &[1.5]), OK);
    assert_eq!(f.set_reals(&vrs.tau[..1], &[f64::NAN]), ERROR);
    assert!(f.log.has(ERROR, &["non-finite", "tau[1]"]), "{}", f.log.dump());
    assert_eq!(
        f.get_reals(&vrs.tau[..1]),
        vec![1.5],
        "the rejected call changed nothing"
    );
    assert_eq!(f.do_step(0.0, TICK), OK, "the instance is still usable");
}

#[test]
fn diverging_integration_discards_the_step() {
    let lib = Library::load();
    let vrs = Vrs::new();
    let f = Instance::new(&lib, &vrs.guid(), true);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.set_reals(&[vrs.vr("dq0[2]")], &[1e300]), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK);
    let q0 = f.get_reals(&vrs.q);
    assert_eq!(f.do_step(0.0, 10.0 * TICK), DISCARD, "{}", f.log.dump());
    assert!(f.log.has(DISCARD, &["integration failed"]), "{}", f.log.dump());
    assert_eq!(f.last_successful_time(), 0.0);
    assert_eq!(f.get_reals(&vrs.q), q0, "the state was left as it was");
    assert!(!f.get_bool(vrs.vr("in_end_stop")));
}
