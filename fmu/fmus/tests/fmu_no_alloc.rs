//! The plant and controller FMUs step without heap allocation: `fmi2SetReal`, `fmi2DoStep` and
//! `fmi2GetReal` of both, called in-process through the exported C functions (Rust linkage,
//! so that this test's counting allocator sees the FMUs' allocations; a dlopen'ed library
//! would bring its own allocator), over the whole Path Switch drilling experiment replayed
//! from its recorded wrench: path following, force accumulation, two transitions (planning
//! included) and drilling, 61 000 steps.
#![allow(unsafe_code)]

use std::ffi::{c_void, CString};

use pathsnap_fmu::ffi::{
    fmi2CallbackFunctions, fmi2CoSimulation, fmi2Component, fmi2False, fmi2Status, fmi2True, fmi2ValueReference,
};
use pathsnap_fmu::ModelSpec;
use pathsnap_fmus::controller::TICK;
use pathsnap_fmus::replay::{record, Recording};
use pathsnap_fmus::{
    fmi2DoStep, fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2FreeInstance, fmi2GetReal,
    fmi2Instantiate, fmi2SetBoolean, fmi2SetInteger, fmi2SetReal, fmi2SetString, fmi2SetupExperiment, ControllerFmu,
    PlantFmu,
};
use pathsnap_testutil::{allocations_during, CountingAllocator};

#[global_allocator]
static ALLOC: CountingAllocator = CountingAllocator;

const OK: fmi2Status = fmi2Status::fmi2OK;

struct Fmu {
    c: fmi2Component,
    spec: ModelSpec,
}

impl Fmu {
    /// An instance without a logger (nothing is logged) and without resources.
    fn new(spec: ModelSpec) -> Fmu {
        let functions = fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut::<c_void>(),
        };
        let name = CString::new("no-alloc").expect("name");
        let guid = CString::new(spec.guid()).expect("guid");
        // SAFETY: valid strings and callbacks for the duration of the call.
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                std::ptr::null(),
                &functions,
                fmi2False,
                fmi2False,
            )
        };
        assert!(!c.is_null(), "fmi2Instantiate failed");
        Fmu { c, spec }
    }
    fn vr(&self, name: &str) -> fmi2ValueReference {
        self.spec.vr_of(name).unwrap_or_else(|| panic!("no variable {name}"))
    }
    fn arr<const K: usize>(&self, name: &str) -> [fmi2ValueReference; K] {
        std::array::from_fn(|i| self.vr(&format!("{name}[{}]", i + 1)))
    }
    fn set_string(&self, name: &str, value: &str) {
        let v = CString::new(value).expect("string");
        let p = v.as_ptr();
        // SAFETY: one value reference, one string.
        assert_eq!(unsafe { fmi2SetString(self.c, &self.vr(name), 1, &p) }, OK, "{name}");
    }
    fn set_bool(&self, name: &str, value: bool) {
        let v = if value { fmi2True } else { fmi2False };
        // SAFETY: one element.
        assert_eq!(unsafe { fmi2SetBoolean(self.c, &self.vr(name), 1, &v) }, OK, "{name}");
    }
    fn set_int(&self, name: &str, value: i32) {
        // SAFETY: one element.
        assert_eq!(
            unsafe { fmi2SetInteger(self.c, &self.vr(name), 1, &value) },
            OK,
            "{name}"
        );
    }
    fn set<const K: usize>(&self, vrs: &[fmi2ValueReference; K], v: &[f64; K]) {
        // SAFETY: arrays of length K.
        let s = unsafe { fmi2SetReal(self.c, vrs.as_ptr(), K, v.as_ptr()) };
        assert_eq!(s, OK);
    }
    fn get<const K: usize>(&self, vrs: &[fmi2ValueReference; K]) -> [f64; K] {
        let mut v = [0.0; K];
        // SAFETY: arrays of length K.
        let s = unsafe { fmi2GetReal(self.c, vrs.as_ptr(), K, v.as_mut_ptr()) };
        assert_eq!(s, OK);
        v
    }
    fn start(&self) {
        // SAFETY: live instance.
        unsafe {
            assert_eq!(fmi2SetupExperiment(self.c, fmi2False, 0.0, 0.0, fmi2False, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(self.c), OK);
            assert_eq!(fmi2ExitInitializationMode(self.c), OK);
        }
    }
    fn step(&self, t: f64) {
        // SAFETY: live instance.
        assert_eq!(unsafe { fmi2DoStep(self.c, t, TICK, fmi2True) }, OK, "doStep at {t}");
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: live instance, not used afterwards.
        unsafe { fmi2FreeInstance(self.c) }
    }
}

#[test]
fn stepping_the_plant_and_controller_fmus_allocates_nothing() {
    let scenario = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/path_switch_drilling.rhai");
    let rec = record(&scenario, "", 0).expect("record the default scenario");
    let s = &rec.setup;
    assert!(rec.steps.iter().all(|st| st.mode == s.mode), "one mode throughout");

    let plant = Fmu::new(ModelSpec::of::<PlantFmu>().expect("plant spec"));
    let ctrl = Fmu::new(ModelSpec::of::<ControllerFmu>().expect("controller spec"));
    plant.set(&plant.arr::<7>("q0"), &s.q0);
    plant.set_string("inertia_set", &s.plant_inertia_set);
    plant.set_string("tool", &s.tool);
    for (name, value) in [
        ("tasks", &s.tasks),
        ("preset", &s.preset),
        ("inertia_set", &s.controller_inertia_set),
        ("tool", &s.tool),
    ] {
        ctrl.set_string(name, value);
    }
    ctrl.set_bool("tau_ext_feedback", s.tau_ext_feedback);
    ctrl.set_bool("torque_saturation", s.torque_saturation);
    ctrl.set_int("mode", s.mode);
    ctrl.set_int("follow_path", s.follow_path);
    plant.start();
    ctrl.start();

    let measured_p: [[fmi2ValueReference; 7]; 3] = [plant.arr("q"), plant.arr("dq"), plant.arr("tau_ext")];
    let measured_c: [[fmi2ValueReference; 7]; 3] = [ctrl.arr("q"), ctrl.arr("dq"), ctrl.arr("tau_ext")];
    let (tau_c, tau_p, f_ext) = (ctrl.arr::<7>("tau"), plant.arr::<7>("tau"), plant.arr::<6>("f_ext"));
    let tcp = plant.arr::<3>("tcp_pos");
    let exchange = || {
        for (p, c) in measured_p.iter().zip(&measured_c) {
            ctrl.set(c, &plant.get(p));
        }
    };
    exchange();
    plant.set(&tau_p, &ctrl.get(&tau_c));

    let mut differing = 0u64;
    let n = allocations_during(|| {
        for (k, step) in rec.steps.iter().enumerate() {
            let t = Recording::time(k);
            ctrl.step(t);
            plant.set(&tau_p, &ctrl.get(&tau_c));
            plant.set(&f_ext, &step.wrench);
            plant.step(t);
            exchange();
            let p = plant.get(&tcp);
            for (a, b) in p.iter().zip(&step.tcp_pos) {
                differing += u64::from(a.to_bits() != b.to_bits());
            }
        }
    });
    eprintln!(
        "{} steps of both FMUs: {n} allocations; {differing} TCP coordinates differ from the native run",
        rec.steps.len()
    );
    assert_eq!(
        differing, 0,
        "the in-process FMU pair reproduces the native run bit for bit"
    );
    assert_eq!(n, 0, "fmi2SetReal / fmi2DoStep / fmi2GetReal allocated {n} times");
}

/// With an identified model installed (the gravity torque from the base parameters, the
/// tool's identified load data) the controller FMU's step allocates nothing either.
#[test]
fn the_controller_fmu_with_an_identified_model_allocates_nothing() {
    use pathsnap_models::{iiwa14, BaseParameters, GravityParams, InertiaSet, ToolKind};
    let nominal = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let truth = iiwa14(InertiaSet::DrakeMenagerie, ToolKind::Drill).expect("model");
    let base = BaseParameters::of_model(&nominal);
    let beta = base.project(&GravityParams::of_model(&truth));
    let tool = truth.tool().inertia.expect("drill");
    let json = serde_json::json!({
        "format": pathsnap_sim::IDENTIFIED_MODEL_FORMAT,
        "tool_mass": tool.mass * 1.25,
        "tool_cog": [tool.com.x + 0.02, tool.com.y, tool.com.z],
        "base_names": base.names(),
        "base_params": beta.iter().copied().collect::<Vec<f64>>(),
    })
    .to_string();
    let ctrl = Fmu::new(ModelSpec::of::<ControllerFmu>().expect("controller spec"));
    ctrl.set_string("identified_model", &json);
    ctrl.set_int("mode", 1);
    ctrl.start();
    let (q, dq, tau) = (ctrl.arr::<7>("q"), ctrl.arr::<7>("dq"), ctrl.arr::<7>("tau"));
    let q0 = pathsnap_fmus::tasks::q_before_hole(0);
    let mut sum = 0.0;
    let n = allocations_during(|| {
        for k in 0..2000 {
            let t = k as f64 * TICK;
            let qk: [f64; 7] = std::array::from_fn(|i| q0[i] + 0.05 * (t * (1.0 + i as f64)).sin());
            let dqk: [f64; 7] = std::array::from_fn(|i| 0.05 * (1.0 + i as f64) * (t * (1.0 + i as f64)).cos());
            ctrl.set(&q, &qk);
            ctrl.set(&dq, &dqk);
            ctrl.step(t);
            sum += ctrl.get(&tau).iter().sum::<f64>();
        }
    });
    assert!(sum.is_finite());
    assert_eq!(n, 0, "2000 Snap-In steps with an identified model allocated {n} times");
}
