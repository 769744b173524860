//! What an FMU costs over the native model: one 1 ms step natively and as `fmi2DoStep` of the
//! compiled `libpathsnap_fmus.so`, loaded with dlopen as a master loads it (the harness of the
//! FMU-in-the-loop tests).
//!
//! * `native_plant_step` / `fmu_plant_do_step`: the plant (RK4, internal gravity compensation,
//!   at rest with zero torque, the plant FMU's other defaults);
//! * `native_controller_step` / `fmu_controller_do_step`: the Path Switch controller (preset
//!   `path_switch`, the bundled drilling tasks) on constant measurements 4 cm before hole 2;
//!   `fmu_controller_exchange_step` adds what a master does every step: set `q`, `dq`,
//!   `tau_ext`, get `tau`;
//! * `native_cell_step` / `fmu_cell_do_step`: the whole cell (plant, controller, operator,
//!   drill) in Path Switch before hole 1 with the operator's hands off; the FMU runs it from a
//!   scenario on its worker thread, so `fmu_cell_do_step` includes the hand-over between the
//!   master's thread and the worker at every tick.

#![allow(unsafe_code)]

#[path = "../tests/support/mod.rs"]
mod support;

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::SVector;
use pathsnap_control::{ControllerInput, Mode, Preset};
use pathsnap_fmu::ModelSpec;
use pathsnap_fmus::controller::{default_controller, TICK};
use pathsnap_fmus::tasks::q_before_hole;
use pathsnap_fmus::{CellFmu, ControllerFmu, PlantFmu};
use pathsnap_models::{iiwa14, InertiaSet, ToolKind};
use pathsnap_plant::{Plant, PlantConfig, PlantInput, PlantState};
use pathsnap_sim::{Cell, CellConfig};
use support::{Instance, Library, OK};

fn arr(spec: &ModelSpec, name: &str, n: usize) -> Vec<u32> {
    (1..=n)
        .map(|i| spec.vr_of(&format!("{name}[{i}]")).expect("variable"))
        .collect()
}

fn started<'a>(lib: &'a Library, spec: &ModelSpec, set: impl FnOnce(&Instance<'a>)) -> Instance<'a> {
    let f = Instance::new(lib, spec.guid(), false);
    set(&f);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK, "{}", f.log.dump());
    f
}

fn bench(c: &mut Criterion) {
    let lib = Library::load();
    let q_hole2 = q_before_hole(1);

    // Plant.
    let model = iiwa14(InertiaSet::LbrstackCad, ToolKind::Drill).expect("model");
    let config = PlantConfig {
        internal_gravity_compensation: true,
        ..PlantConfig::default()
    };
    let mut plant = Plant::new(model, config, PlantState::at_rest(SVector::from(q_hole2))).expect("plant");
    let input = PlantInput::default();
    c.bench_function("native_plant_step", |b| {
        b.iter(|| black_box(plant.step(TICK, black_box(&input)).map(|o| o.q[0]).unwrap_or(0.0)))
    });
    let ps = ModelSpec::of::<PlantFmu>().expect("plant spec");
    let fp = started(&lib, &ps, |f| {
        assert_eq!(f.set_reals(&arr(&ps, "q0", 7), &q_hole2), OK);
        assert_eq!(
            f.set_bool(ps.vr_of("internal_gravity_compensation").expect("vr"), true),
            OK
        );
    });
    let mut t = 0.0;
    c.bench_function("fmu_plant_do_step", |b| {
        b.iter(|| {
            let s = fp.do_step(t, TICK);
            assert_eq!(s, OK, "plant doStep at t = {t}");
            t += TICK;
            black_box(s)
        })
    });

    // Controller.
    let mut ctrl = default_controller(Preset::PathSwitch.name(), Mode::PathSwitch).expect("controller");
    let measured = ControllerInput {
        q: SVector::from(q_hole2),
        qd: SVector::zeros(),
        tau_ext: SVector::zeros(),
    };
    c.bench_function("native_controller_step", |b| {
        b.iter(|| black_box(ctrl.step(black_box(&measured)).map(|tau| tau[0]).unwrap_or(0.0)))
    });
    let cs = ModelSpec::of::<ControllerFmu>().expect("controller spec");
    let (q_vr, dq_vr, ext_vr, tau_vr) = (
        arr(&cs, "q", 7),
        arr(&cs, "dq", 7),
        arr(&cs, "tau_ext", 7),
        arr(&cs, "tau", 7),
    );
    let fc = started(&lib, &cs, |f| {
        assert_eq!(f.set_string(cs.vr_of("preset").expect("vr"), "path_switch"), OK);
        assert_eq!(f.set_integer(cs.vr_of("mode").expect("vr"), 3), OK);
        assert_eq!(f.set_reals(&q_vr, &q_hole2), OK);
    });
    let mut t = 0.0;
    c.bench_function("fmu_controller_do_step", |b| {
        b.iter(|| {
            let s = fc.do_step(t, TICK);
            assert_eq!(s, OK, "controller doStep at t = {t}");
            t += TICK;
            black_box(s)
        })
    });
    let zeros = [0.0; 7];
    let mut tau = [0.0; 7];
    c.bench_function("fmu_controller_exchange_step", |b| {
        b.iter(|| {
            fc.set_reals(&q_vr, black_box(&q_hole2));
            fc.set_reals(&dq_vr, &zeros);
            fc.set_reals(&ext_vr, &zeros);
            let s = fc.do_step(t, TICK);
            assert_eq!(s, OK, "controller doStep at t = {t}");
            fc.get_reals_into(&tau_vr, &mut tau);
            t += TICK;
            black_box((s, tau[0]))
        })
    });

    // Cell.
    let mut cell = Cell::new(CellConfig {
        mode: Mode::PathSwitch,
        params: Preset::PathSwitch.params(),
        ..CellConfig::default()
    })
    .expect("cell");
    c.bench_function("native_cell_step", |b| {
        b.iter(|| {
            cell.step().expect("cell step");
            black_box(cell.t())
        })
    });
    let dir = std::env::temp_dir().join(format!("pathsnap-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let scenario = dir.join("hold.rhai");
    std::fs::write(
        &scenario,
        "mode(\"path_switch\", \"path_switch\");\nstart_before_hole(1);\nrun(3600.0);\n",
    )
    .expect("scenario");
    let cell_spec = ModelSpec::of::<CellFmu>().expect("cell spec");
    let fcell = started(&lib, &cell_spec, |f| {
        let path = scenario.to_str().expect("UTF-8 path");
        assert_eq!(f.set_string(cell_spec.vr_of("scenario").expect("vr"), path), OK);
    });
    let mut t = 0.0;
    c.bench_function("fmu_cell_do_step", |b| {
        b.iter(|| {
            let s = fcell.do_step(t, TICK);
            assert_eq!(s, OK, "cell doStep at t = {t} (the scenario lasts 3600 s)");
            t += TICK;
            black_box(s)
        })
    });
    drop(fcell);
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group! {
    name = fmu;
    // 2.5 s per benchmark: the cell's scenario (3600 s, the scripting limit, at ~5 us per
    // step) outlasts it.
    config = Criterion::default().warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2));
    targets = bench
}
criterion_main!(fmu);
