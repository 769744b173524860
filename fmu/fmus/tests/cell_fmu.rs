//! FMU in the loop: the compiled `libpathsnap_fmus.so` (dlopen) serving `pathsnap_cell`, against
//! the native run of the same scenario (`pathsnap_fmus::cell::run_native`: `Scenario::run` with
//! a step hook on the test thread) -- every output at every step, bit for bit -- plus the cell
//! FMU's errors, the end of a scenario, and instance isolation. The worker-thread life cycle is
//! checked in `cell_fmu_threads.rs` (its own process, so that the thread count is its own).

mod support;

use std::os::raw::c_int;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use pathsnap_fmu::{Causality, ModelSpec, VarType};
use pathsnap_fmus::cell::{run_native, CellOutputs, DEFAULT_SCENARIO};
use pathsnap_fmus::{CellFmu, ExportedFmu};
use support::{Instance, Library, DISCARD, ERROR, OK};

const DT: f64 = 1e-3;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// The archive's resources, unpacked once per test process.
fn resources() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("pathsnap_cell_res_{}", std::process::id()));
        for (name, data) in CellFmu::archive_files() {
            let rel = name.strip_prefix("resources/").expect("under resources/");
            let path = dir.join(rel);
            std::fs::create_dir_all(path.parent().expect("parent")).expect("mkdir");
            std::fs::write(&path, data).expect("write resource");
        }
        dir
    })
}

/// The cell FMU's outputs by type, in table order.
struct Outputs {
    spec: ModelSpec,
    reals: Vec<u32>,
    ints: Vec<u32>,
    bools: Vec<u32>,
    order: Vec<VarType>,
}

impl Outputs {
    fn new() -> Outputs {
        let spec = ModelSpec::of::<CellFmu>().expect("valid cell FMU");
        let (mut reals, mut ints, mut bools, mut order) = (vec![], vec![], vec![], vec![]);
        for (i, v) in spec.info().variables.iter().enumerate() {
            if v.causality != Causality::Output {
                continue;
            }
            let vr = u32::try_from(i).expect("vr");
            let ty = v.ty;
            match ty {
                VarType::Real => reals.push(vr),
                VarType::Integer => ints.push(vr),
                VarType::Boolean => bools.push(vr),
                VarType::String => panic!("no String outputs"),
            }
            order.push(ty);
        }
        Outputs {
            spec,
            reals,
            ints,
            bools,
            order,
        }
    }

    fn vr(&self, name: &str) -> u32 {
        self.spec.vr_of(name).unwrap_or_else(|| panic!("no variable {name}"))
    }

    fn guid(&self) -> String {
        self.spec.guid().to_string()
    }

    /// Every output of `f` now, in table order, as numbers.
    fn read(&self, f: &Instance<'_>) -> Vec<f64> {
        let r = f.get_reals(&self.reals);
        let i = f.get_integers(&self.ints);
        let b = f.get_bools(&self.bools);
        let (mut ri, mut ii, mut bi) = (r.into_iter(), i.into_iter(), b.into_iter());
        self.order
            .iter()
            .map(|t| match t {
                VarType::Real => ri.next().expect("real"),
                VarType::Integer => f64::from(ii.next().expect("int")),
                _ => f64::from(u8::from(bi.next().expect("bool"))),
            })
            .collect()
    }
}

fn values(o: &CellOutputs) -> Vec<f64> {
    o.named_values().into_iter().map(|(_, v)| v).collect()
}

fn names() -> Vec<String> {
    CellOutputs::initial()
        .named_values()
        .into_iter()
        .map(|(n, _)| n)
        .collect()
}

/// Compares two rows bit for bit, naming the first differing output.
fn assert_row_eq(k: usize, fmu: &[f64], native: &[f64]) {
    assert_eq!(fmu.len(), native.len());
    for (j, (a, b)) in fmu.iter().zip(native).enumerate() {
        assert!(
            a.to_bits() == b.to_bits(),
            "step {k}: output {} = {a:e} (FMU) vs {b:e} (native)",
            names()[j]
        );
    }
}

struct CellSetup<'a> {
    scenario: &'a str,
    set: &'a str,
    seed: i32,
}

fn instance<'a>(lib: &'a Library, o: &Outputs, s: &CellSetup<'_>) -> Instance<'a> {
    instance_logging(lib, o, s, false)
}

fn instance_logging<'a>(lib: &'a Library, o: &Outputs, s: &CellSetup<'_>, logging: bool) -> Instance<'a> {
    let uri = format!("file://{}", resources().display());
    let f = Instance::with_resources(lib, &o.guid(), logging, Some(&uri));
    assert_eq!(f.set_string(o.vr("scenario"), s.scenario), OK);
    assert_eq!(f.set_string(o.vr("set"), s.set), OK);
    assert_eq!(f.set_integer(o.vr("seed"), s.seed), OK);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter_init(), OK);
    f
}

fn started<'a>(lib: &'a Library, o: &Outputs, s: &CellSetup<'_>) -> Instance<'a> {
    let f = instance(lib, o, s);
    assert_eq!(f.exit_init(), OK, "{}", f.log.dump());
    f
}

fn native(s: &CellSetup<'_>, max_steps: Option<u64>) -> Vec<CellOutputs> {
    let path = if s.scenario.is_empty() {
        repo().join(DEFAULT_SCENARIO)
    } else {
        repo().join(s.scenario)
    };
    let seed = u64::try_from(s.seed).expect("seed");
    run_native(&path, s.set, seed, max_steps).expect("native run").rows
}

/// Steps the FMU 1 ms at a time until it discards (or `max_steps`), comparing every output at
/// every step with the native rows. Returns the number of steps.
fn compare(f: &Instance<'_>, o: &Outputs, rows: &[CellOutputs], max_steps: Option<usize>) -> usize {
    assert_row_eq(0, &o.read(f), &values(&rows[0]));
    let mut k = 0;
    loop {
        if max_steps.is_some_and(|m| k >= m) {
            return k;
        }
        let s = f.do_step(k as f64 * DT, DT);
        if s == DISCARD {
            assert_eq!(
                k + 1,
                rows.len(),
                "the FMU ended after {k} steps, the native run after {}",
                rows.len() - 1
            );
            return k;
        }
        assert_eq!(s, OK, "step {k}:\n{}", f.log.dump());
        k += 1;
        assert!(
            k < rows.len(),
            "the FMU runs past the native run's {} steps",
            rows.len() - 1
        );
        assert_row_eq(k, &o.read(f), &values(&rows[k]));
    }
}

#[test]
fn a_regression_scenario_equals_the_native_run_bit_for_bit() {
    let lib = Library::load();
    let o = Outputs::new();
    let s = CellSetup {
        scenario: "scenarios/regression/snap_in.rhai",
        set: "",
        seed: 0,
    };
    let rows = native(&s, None);
    let f = started(&lib, &o, &s);
    let n = compare(&f, &o, &rows, None);
    let last = rows.last().expect("rows");
    println!(
        "snap_in.rhai through the cell FMU: {n} steps ({} s), bit-identical to the native run; snap_count {}, mu[1] \
         {:.4}",
        last.cell.t, last.cell.snaps, last.cell.mu[0]
    );
    assert!(n > 5000, "{n} steps");
    assert!(last.scenario_done && last.expectations_failed == 0);
    assert_eq!(last.cell.snaps, 1);
    assert!(f.terminated(), "terminated status after the discard");
    assert!((f.last_successful_time() - n as f64 * DT).abs() < 1e-9);
    assert_eq!(f.terminate(), OK);
}

#[test]
fn set_and_seed_reach_the_run_and_terminate_stops_it_midway() {
    let lib = Library::load();
    let o = Outputs::new();
    // Path Switch with a lower belief threshold and a stronger push, seed 7: the first 3 s.
    let s = CellSetup {
        scenario: "scenarios/regression/switch.rhai",
        set: "switch.b_th=0.75; operator.tremor_std=0.8",
        seed: 7,
    };
    let rows = native(&s, Some(3000));
    let other_seed = native(&CellSetup { seed: 8, ..s }, Some(3000));
    assert_ne!(
        values(&rows[2000]),
        values(&other_seed[2000]),
        "the seed changes the tremor"
    );
    let unset = native(&CellSetup { set: "", ..s }, Some(3000));
    assert_ne!(
        values(&rows[2000]),
        values(&unset[2000]),
        "the overrides change the run"
    );
    let f = started(&lib, &o, &s);
    assert_eq!(f.get_string(o.vr("set")), s.set);
    assert_eq!(compare(&f, &o, &rows, Some(3000)), 3000);
    assert!(!f.get_bool(o.vr("scenario_done")));
    assert_eq!(f.terminate(), OK, "{}", f.log.dump());
    // The outputs stay readable after fmi2Terminate.
    assert_row_eq(3000, &o.read(&f), &values(&rows[3000]));
}

#[test]
fn the_default_scenario_equals_the_native_run_for_its_whole_length() {
    let lib = Library::load();
    let o = Outputs::new();
    let s = CellSetup {
        scenario: "",
        set: "",
        seed: 0,
    };
    let started_at = std::time::Instant::now();
    let rows = native(&s, None);
    let native_s = started_at.elapsed().as_secs_f64();
    let f = started(&lib, &o, &s);
    let t0 = std::time::Instant::now();
    let n = compare(&f, &o, &rows, None);
    let last = rows.last().expect("rows");
    println!(
        "path_switch_drilling.rhai (the default) through the cell FMU: {n} steps = {} s bit-identical to the native \
         run (native {native_s:.1} s, FMU + comparison {:.1} s of wall time); holes {}, switches {}",
        last.cell.t,
        t0.elapsed().as_secs_f64(),
        last.cell.holes_drilled,
        last.cell.switches
    );
    assert!(last.cell.t > 55.0, "{} s", last.cell.t);
    assert_eq!(last.cell.holes_drilled, 3);
    assert!(last.cell.switches >= 2);
    assert!(last.scenario_done && last.expectations_failed == 0);
    assert!(!rows[n - 1].scenario_done, "done only at the last step");
}

/// `fmi2ExitInitializationMode` fails with `fmi2Error`; the error log contains every needle.
fn init_fails(s: &CellSetup<'_>, needles: &[&str]) {
    let lib = Library::load();
    let o = Outputs::new();
    let f = instance(&lib, &o, s);
    assert_eq!(f.exit_init(), ERROR, "{}", f.log.dump());
    assert!(
        f.log.has(ERROR, needles),
        "no error log with {needles:?}:\n{}",
        f.log.dump()
    );
}

fn script(name: &str, text: &str) -> String {
    let dir = std::env::temp_dir().join(format!("pathsnap_cell_scripts_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("mkdir");
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write script");
    path.display().to_string()
}

#[test]
fn bad_parameters_and_scripts_fail_initialization_naming_the_cause() {
    let ok = |scenario| CellSetup {
        scenario,
        set: "",
        seed: 0,
    };
    init_fails(
        &ok("/nonexistent/cell.rhai"),
        &["parameter 'scenario'", "/nonexistent/cell.rhai"],
    );
    init_fails(
        &ok("scenarios/nope.rhai"),
        &["parameter 'scenario'", "scenarios/nope.rhai"],
    );
    let bad = script("malformed.rhai", "run(0.1);\nlet x = ;\n");
    init_fails(&ok(&bad), &["malformed.rhai:2:", "syntax error"]);
    let unknown = script("unknown_fn.rhai", "run_for(0.1);\n");
    init_fails(&ok(&unknown), &["unknown_fn.rhai:1:", "unknown function 'run_for'"]);
    // A runtime error before the first step.
    let early = script("early.rhai", "mode(\"warp\");\nrun(0.1);\n");
    init_fails(&ok(&early), &["early.rhai:1:", "warp"]);
    let set = |set| CellSetup {
        scenario: "scenarios/regression/snap_in.rhai",
        set,
        seed: 0,
    };
    init_fails(&set("snap.c_t=4;nonsense"), &["parameter 'set'", "entry 2", "nonsense"]);
    init_fails(&set("snap.c_tt=4"), &["parameter 'set'", "snap.c_tt"]);
    init_fails(
        &set("push_force=60"),
        &["parameter 'set'", "push_force", "reads no variable"],
    );
    init_fails(&set("snap.d0_t=0.2"), &["parameter 'set'", "snap.d0_t", "4.20"]);
    init_fails(&set("dt=0.002"), &["dt = 0.002 s", "0.001 s"]);
}

#[test]
fn a_script_failing_while_running_fails_that_step() {
    let lib = Library::load();
    let o = Outputs::new();
    // A computed mode name (a literal one is caught before the run starts).
    let failing = script(
        "late.rhai",
        "run(0.003);\nmode(variable(\"m\", \"warp\"));\nrun(1.0);\n",
    );
    let f = started(
        &lib,
        &o,
        &CellSetup {
            scenario: &failing,
            set: "",
            seed: 0,
        },
    );
    for k in 0..3 {
        assert_eq!(f.do_step(k as f64 * DT, DT), OK, "{}", f.log.dump());
    }
    assert!(f.get_bool(o.vr("scenario_done")), "the script ended after step 3");
    assert_eq!(f.do_step(3.0 * DT, DT), ERROR);
    assert!(
        f.log
            .has(ERROR, &["scenario failed at t = 0.003 s", "late.rhai:2:", "warp"]),
        "{}",
        f.log.dump()
    );
}

/// `payload_identification=true` works in the cell FMU: the identification runs inside
/// `fmi2ExitInitializationMode` (before the scenario's first step, as in `pathsnap run`), the
/// outputs equal the native run's bit for bit, and the expectations at rest that only hold
/// with the identified model (0.2 mm, 0.001; without it 4 mm, 0.016) pass.
#[test]
fn payload_identification_runs_before_the_first_step_as_natively() {
    let lib = Library::load();
    let o = Outputs::new();
    let s = CellSetup {
        scenario: "scenarios/regression/payload_mass.rhai",
        set: "identify=true",
        seed: 0,
    };
    // The scenario holds the drill for 2 s, then checks the offset at rest.
    let steps = 2010;
    let rows = native(&s, Some(steps as u64 + 1));
    let f = instance_logging(&lib, &o, &s, true);
    assert_eq!(f.exit_init(), OK, "{}", f.log.dump());
    assert_eq!(compare(&f, &o, &rows, Some(steps)), steps);
    assert_eq!(f.get_integer(o.vr("expectations_failed")), 0, "{}", f.log.dump());
    assert_eq!(f.terminate(), OK);
}

#[test]
fn stepping_past_the_end_is_discarded_and_expectations_are_counted() {
    let lib = Library::load();
    let o = Outputs::new();
    let short = script(
        "short.rhai",
        "run(0.002);\nexpect(false, \"deliberately false\");\nrun(0.002);\nexpect(time() > 1.0, \"after the last step\");\n",
    );
    let f = instance_logging(
        &lib,
        &o,
        &CellSetup {
            scenario: &short,
            set: "",
            seed: 0,
        },
        true,
    );
    assert_eq!(f.exit_init(), OK, "{}", f.log.dump());
    let failed = |f: &Instance<'_>| f.get_integer(o.vr("expectations_failed"));
    let mut seen = vec![failed(&f)];
    for k in 0..4 {
        assert_eq!(f.do_step(k as f64 * DT, DT), OK, "{}", f.log.dump());
        seen.push(failed(&f));
        assert_eq!(f.get_bool(o.vr("scenario_done")), k == 3);
    }
    // The failure between steps 2 and 3 counts from step 3; the one after the last step at it.
    assert_eq!(seen, [0, 0, 0, 1, 2]);
    // One doStep over several ticks: discarded at the end of the scenario.
    assert_eq!(f.do_step(4.0 * DT, 10.0 * DT), DISCARD);
    assert!(f.terminated());
    assert!(
        (f.last_successful_time() - 0.004).abs() < 1e-12,
        "{}",
        f.last_successful_time()
    );
    assert!(
        f.log.has(DISCARD, &["scenario finished at t = 0.004", "2 failed"]),
        "{}",
        f.log.dump()
    );
    assert_eq!(f.terminate(), OK);
}

#[test]
fn scenario_events_and_failed_expectations_are_logged() {
    let lib = Library::load();
    let o = Outputs::new();
    let uri = format!("file://{}", resources().display());
    let f = Instance::with_resources(&lib, &o.guid(), true, Some(&uri));
    let text = script(
        "logged.rhai",
        "mode(\"snap_in\", \"snap_in\");\nrun(0.5);\nnote(\"a note\");\nexpect(false, \"a failure\");\nrun(0.01);\n",
    );
    assert_eq!(f.set_string(o.vr("scenario"), &text), OK);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK, "{}", f.log.dump());
    let mut k = 0;
    while f.do_step(k as f64 * DT, DT) == OK {
        k += 1;
    }
    assert_eq!(k, 510);
    let warning: c_int = 1;
    assert!(f.log.has(OK, &["snap in: hole1"]), "{}", f.log.dump());
    assert!(f.log.has(OK, &["a note"]), "{}", f.log.dump());
    assert!(
        f.log
            .has(warning, &["expectation failed", "logged.rhai:4:", "a failure"]),
        "{}",
        f.log.dump()
    );
    assert!(
        f.log.has(warning, &["scenario finished at t = 0.51", "1 failed"]),
        "{}",
        f.log.dump()
    );
    assert!(f.log.has(OK, &["cell initialized", "logged.rhai"]), "{}", f.log.dump());
}

#[test]
fn fmu_state_is_not_supported() {
    let lib = Library::load();
    let o = Outputs::new();
    let s = CellSetup {
        scenario: "scenarios/regression/snap_in.rhai",
        set: "",
        seed: 0,
    };
    let f = started(&lib, &o, &s);
    assert_eq!(f.do_step(0.0, DT), OK);
    assert_eq!(f.try_get_state(), ERROR);
    assert!(
        f.log.has(ERROR, &["canGetAndSetFMUstate=\"false\""]),
        "{}",
        f.log.dump()
    );
    assert!(!o.spec.info().can_get_and_set_fmu_state && !o.spec.info().can_serialize_fmu_state);
    // The instance is unharmed.
    assert_eq!(f.do_step(DT, DT), OK, "{}", f.log.dump());
}

#[test]
fn two_instances_in_turn_equal_each_alone() {
    let lib = Library::load();
    let o = Outputs::new();
    let a = CellSetup {
        scenario: "scenarios/regression/switch.rhai",
        set: "",
        seed: 1,
    };
    let b = CellSetup {
        scenario: "scenarios/regression/snap_in.rhai",
        set: "snap.c_t=4",
        seed: 2,
    };
    let steps = 2000;
    let (ra, rb) = (native(&a, Some(steps as u64)), native(&b, Some(steps as u64)));
    let (fa, fb) = (started(&lib, &o, &a), started(&lib, &o, &b));
    for k in 0..steps {
        for (f, rows) in [(&fa, &ra), (&fb, &rb)] {
            assert_eq!(f.do_step(k as f64 * DT, DT), OK, "{}", f.log.dump());
            assert_row_eq(k + 1, &o.read(f), &values(&rows[k + 1]));
        }
    }
    // Reset and run one again alone.
    assert_eq!(fb.reset(), OK, "{}", fb.log.dump());
    assert_eq!(fb.set_string(o.vr("scenario"), b.scenario), OK);
    assert_eq!(fb.set_string(o.vr("set"), b.set), OK);
    assert_eq!(fb.set_integer(o.vr("seed"), b.seed), OK);
    assert_eq!(fb.setup(0.0), OK);
    assert_eq!(fb.enter_init(), OK);
    assert_eq!(fb.exit_init(), OK, "{}", fb.log.dump());
    assert_eq!(compare(&fb, &o, &rb, Some(500)), 500);
}

#[test]
fn initial_outputs_depend_on_the_declared_parameters_and_the_default_run_ends_ok() {
    let lib = Library::load();
    let o = Outputs::new();
    // Declared: every output's InitialUnknowns entry lists scenario, set and seed.
    let vars = o.spec.info().variables.as_slice();
    let declared: Vec<&str> = pathsnap_fmus::cell::INITIAL_DEPENDENCIES.to_vec();
    let mut n_outputs = 0;
    for (i, v) in vars.iter().enumerate() {
        if v.causality != Causality::Output {
            continue;
        }
        n_outputs += 1;
        let deps = o
            .spec
            .initial_dependencies(i)
            .unwrap_or_else(|| panic!("{} has no initial dependencies", v.name));
        let mut names: Vec<&str> = deps.iter().map(|&d| vars[d].name.as_str()).collect();
        names.sort_unstable();
        let mut want = declared.clone();
        want.sort_unstable();
        assert_eq!(names, want, "{}", v.name);
    }
    assert!(n_outputs > 40);
    let initial = |scenario: &str, set: &str, seed: i32| {
        let f = started(&lib, &o, &CellSetup { scenario, set, seed });
        o.read(&f)
    };
    let q7 = o
        .order
        .iter()
        .zip(vars.iter().filter(|v| v.causality == Causality::Output))
        .position(|(_, v)| v.name == "q[7]")
        .expect("q[7]");
    let base = initial("scenarios/path_switch_drilling.rhai", "", 0);
    // Perturbing `scenario`: snap_in_drilling.rhai starts with joint 7 turned by 35 deg.
    let other = initial("scenarios/snap_in_drilling.rhai", "", 0);
    let dq7 = (other[q7] - base[q7]).to_degrees();
    assert!((dq7 - 35.0).abs() < 0.05, "q7 differs by {dq7} deg");
    // Perturbing `set`: a start pose given as a setting.
    let moved = initial(
        "scenarios/path_switch_drilling.rhai",
        "q0=[-0.478, 0.675, -0.033, -1.323, 0.023, 1.143, 0.0]",
        0,
    );
    assert!((moved[q7] - 0.0).abs() < 1e-3 && (base[q7] - moved[q7]).abs() > 0.4);
    // The same parameters give the same initial outputs.
    assert_eq!(initial("scenarios/path_switch_drilling.rhai", "", 0), base);

    // The default experiment ends inside the default scenario: a default run ends with fmi2OK.
    let rows = native(
        &CellSetup {
            scenario: "",
            set: "",
            seed: 0,
        },
        None,
    );
    let end = rows.last().expect("rows").cell.t;
    let stop = pathsnap_fmus::cell::DEFAULT_STOP_TIME;
    assert!(
        stop <= end - DT / 2.0,
        "stop time {stop} s is past the scenario's end {end} s"
    );
    assert!(
        end - stop < 0.5,
        "stop time {stop} s leaves {} s of the scenario out",
        end - stop
    );
    let exp = <CellFmu as pathsnap_fmu::FmuModel>::model_info().default_experiment;
    assert_eq!(exp.stop_time, Some(stop));
}
