//! FMU in the loop: the compiled `libpathsnap_fmus.so` (dlopen) serving a controller and a
//! plant instance, coupled as `examples/fmpy_cosim.py` couples them, against the native
//! closed loop of `pathsnap_fmus::cosim`; plus the controller FMU's misuse, state and
//! instance-isolation tests.

mod support;

use nalgebra::Vector3;
use pathsnap_control::TaskFile;
use pathsnap_fmu::ModelSpec;
use pathsnap_fmus::controller::{MAX_PATHS, TICK};
use pathsnap_fmus::cosim::{CosimSetup, NativeCosim, WrenchSchedule};
use pathsnap_fmus::{ControllerFmu, PlantFmu};
use support::{Instance, Library, ERROR, OK};

/// Value references by name of one model.
struct Vrs {
    spec: ModelSpec,
}

impl Vrs {
    fn of(spec: ModelSpec) -> Vrs {
        Vrs { spec }
    }
    fn vr(&self, name: &str) -> u32 {
        self.spec.vr_of(name).unwrap_or_else(|| panic!("no variable {name}"))
    }
    fn arr(&self, name: &str, n: usize) -> Vec<u32> {
        (1..=n).map(|i| self.vr(&format!("{name}[{i}]"))).collect()
    }
    fn guid(&self) -> String {
        self.spec.guid().to_string()
    }
}

fn controller_vrs() -> Vrs {
    Vrs::of(ModelSpec::of::<ControllerFmu>().expect("valid controller FMU"))
}

fn plant_vrs() -> Vrs {
    Vrs::of(ModelSpec::of::<PlantFmu>().expect("valid plant FMU"))
}

/// A sideways 60 N push from the start pose toward the closest point of the nearest other
/// path, transversal to the start path: zero for 0.5 s, ramp to 60 N over 0.2 s, held until
/// 2 s, ramp down over 0.2 s. One row per tick up to `secs`.
fn sideways_push(setup: &CosimSetup, secs: f64) -> WrenchSchedule {
    let native = NativeCosim::new(setup).expect("native");
    let (y, _) = native.tcp();
    let y = Vector3::from(y);
    let paths = native.controller.paths();
    let dist = |i: usize| (paths[i].sample(paths[i].project(&y, None).theta).pos - y).norm();
    let start = (0..paths.len())
        .min_by(|&a, &b| dist(a).total_cmp(&dist(b)))
        .expect("paths");
    let other = (0..paths.len())
        .filter(|&i| i != start)
        .min_by(|&a, &b| dist(a).total_cmp(&dist(b)))
        .expect("another path");
    let target = paths[other].sample(paths[other].project(&y, None).theta).pos;
    let u = (target - y).normalize();
    let (_, tangent, _) = paths[start].as_line().expect("a line");
    let dir = (u - tangent * tangent.dot(&u)).normalize();
    let rows = (0..=(secs / TICK).round() as usize)
        .map(|k| {
            let t = k as f64 * TICK;
            let f = 60.0 * (((t - 0.5) / 0.2).clamp(0.0, 1.0) - ((t - 2.0) / 0.2).clamp(0.0, 1.0));
            (t, [f * dir.x, f * dir.y, f * dir.z, 0.0, 0.0, 0.0])
        })
        .collect();
    WrenchSchedule::new(rows).expect("schedule")
}

/// One row of a run: plant TCP pose and q, controller tau, active path, beliefs.
#[derive(Debug, Clone, PartialEq)]
struct Row {
    tcp: Vec<f64>,
    q: Vec<f64>,
    tau: Vec<f64>,
    active_path: i32,
    in_transition: bool,
    belief: Vec<f64>,
}

fn native_row(n: &NativeCosim) -> Row {
    let (p, quat) = n.tcp();
    let o = n.last();
    Row {
        tcp: p.iter().chain(&quat).copied().collect(),
        q: n.plant.output().q.as_slice().to_vec(),
        tau: (0..7).map(|i| o.map_or(0.0, |c| c.tau()[i])).collect(),
        active_path: o.and_then(|c| c.signals().active_path()).map_or(0, |a| a as i32 + 1),
        in_transition: o.is_some_and(|c| c.signals().switching()),
        belief: (0..MAX_PATHS)
            .map(|i| o.map_or(0.0, |c| c.signals().path_belief(i)))
            .collect(),
    }
}

fn native_run(setup: &CosimSetup, push: &WrenchSchedule, steps: usize) -> Vec<Row> {
    let mut n = NativeCosim::new(setup).expect("native");
    let mut rows = vec![native_row(&n)];
    for k in 0..steps {
        n.step(push.at(k as f64 * TICK)).expect("native step");
        rows.push(native_row(&n));
    }
    rows
}

/// The two FMU instances, coupled.
struct Coupled<'a> {
    ctrl: Instance<'a>,
    plant: Instance<'a>,
    cv: &'a Vrs,
    pv: &'a Vrs,
    k: usize,
}

impl<'a> Coupled<'a> {
    fn new(lib: &'a Library, cv: &'a Vrs, pv: &'a Vrs, setup: &CosimSetup) -> Coupled<'a> {
        // Logging on for the controller: its Path Switch events are logged.
        let ctrl = Instance::new(lib, &cv.guid(), true);
        let plant = Instance::new(lib, &pv.guid(), false);
        assert_eq!(plant.set_reals(&pv.arr("q0", 7), &setup.q0), OK);
        assert_eq!(ctrl.set_string(cv.vr("preset"), &setup.preset_name()), OK);
        assert_eq!(ctrl.set_integer(cv.vr("mode"), setup.mode), OK);
        assert_eq!(ctrl.set_integer(cv.vr("follow_path"), setup.follow_path), OK);
        for f in [&ctrl, &plant] {
            assert_eq!(f.setup(0.0), OK);
            assert_eq!(f.enter_init(), OK);
            assert_eq!(f.exit_init(), OK, "{}", f.log.dump());
        }
        let c = Coupled {
            ctrl,
            plant,
            cv,
            pv,
            k: 0,
        };
        // The initial outputs: plant -> controller inputs, controller tau -> plant.
        c.exchange_plant_to_controller();
        let tau = c.ctrl.get_reals(&cv.arr("tau", 7));
        assert_eq!(c.plant.set_reals(&pv.arr("tau", 7), &tau), OK);
        c
    }

    fn exchange_plant_to_controller(&self) {
        for name in ["q", "dq", "tau_ext"] {
            let v = self.plant.get_reals(&self.pv.arr(name, 7));
            assert_eq!(self.ctrl.set_reals(&self.cv.arr(name, 7), &v), OK);
        }
    }

    /// Controller step with the plant's outputs, then plant step with its torque.
    fn step(&mut self, wrench: [f64; 6]) {
        let t = self.k as f64 * TICK;
        assert_eq!(self.ctrl.do_step(t, TICK), OK, "{}", self.ctrl.log.dump());
        let tau = self.ctrl.get_reals(&self.cv.arr("tau", 7));
        assert_eq!(self.plant.set_reals(&self.pv.arr("tau", 7), &tau), OK);
        assert_eq!(self.plant.set_reals(&self.pv.arr("f_ext", 6), &wrench), OK);
        assert_eq!(self.plant.do_step(t, TICK), OK, "{}", self.plant.log.dump());
        self.exchange_plant_to_controller();
        self.k += 1;
    }

    fn row(&self) -> Row {
        let (pv, cv) = (self.pv, self.cv);
        let tcp = [pv.arr("tcp_pos", 3), pv.arr("tcp_quat", 4)].concat();
        Row {
            tcp: self.plant.get_reals(&tcp),
            q: self.plant.get_reals(&pv.arr("q", 7)),
            tau: self.ctrl.get_reals(&cv.arr("tau", 7)),
            active_path: self.ctrl.get_integer(cv.vr("active_path")),
            in_transition: self.ctrl.get_bool(cv.vr("in_transition")),
            belief: self.ctrl.get_reals(&cv.arr("belief", MAX_PATHS)),
        }
    }

    fn run(&mut self, push: &WrenchSchedule, steps: usize) -> Vec<Row> {
        (0..steps)
            .map(|_| {
                self.step(push.at(self.k as f64 * TICK));
                self.row()
            })
            .collect()
    }
}

fn max_dev(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

#[test]
fn path_switch_push_fmu_loop_matches_the_native_loop_bit_for_bit() {
    let setup = CosimSetup::default(); // Path Switch, preset path_switch, 4 cm before hole 2
    let secs = 3.0;
    let steps = (secs / TICK).round() as usize;
    let push = sideways_push(&setup, secs);
    let native = native_run(&setup, &push, steps);

    let lib = Library::load();
    let (cv, pv) = (controller_vrs(), plant_vrs());
    let mut c = Coupled::new(&lib, &cv, &pv, &setup);
    let mut fmu = vec![c.row()];
    fmu.extend(c.run(&push, steps));
    assert_eq!(fmu.len(), native.len());

    let (mut dev_tcp, mut dev_all) = (0.0f64, 0.0f64);
    for (k, (f, n)) in fmu.iter().zip(&native).enumerate() {
        let d = max_dev(&f.tcp, &n.tcp);
        assert!(d <= 1e-9, "TCP deviates by {d:e} m at step {k}");
        dev_tcp = dev_tcp.max(d);
        dev_all = dev_all
            .max(d)
            .max(max_dev(&f.q, &n.q))
            .max(max_dev(&f.tau, &n.tau))
            .max(max_dev(&f.belief, &n.belief));
        assert_eq!(
            (f.active_path, f.in_transition),
            (n.active_path, n.in_transition),
            "step {k}"
        );
    }
    let started = native.iter().position(|r| r.in_transition);
    let moved = max_dev(&native[0].tcp[..3], &native[steps].tcp[..3]);
    eprintln!(
        "Path Switch, 60 N sideways push, {secs} s at 1 ms: FMU loop vs native: max |TCP| deviation {dev_tcp:e} m, \
         all compared values {dev_all:e}; transition started at step {started:?}, TCP moved {moved:.3} m"
    );
    assert_eq!(dev_all, 0.0, "the FMU loop should be bit-identical to the native loop");
    assert_eq!(native[1].active_path, 2, "starts on hole2");
    let k0 = started.expect("the push starts a switch");
    assert!(k0 > 500 && k0 < 1500, "switch started at step {k0}");
    assert!(
        c.ctrl.log.has(OK, &["Path Switch transition 2 -> 3 (hole2 -> hole3)"]),
        "the switch is logged:\n{}",
        c.ctrl.log.dump()
    );
    assert!(moved > 0.005, "the push moved the TCP");
}

#[test]
fn fmu_state_restores_the_coupled_run_bit_for_bit_also_in_fresh_instances() {
    let setup = CosimSetup::default();
    let push = sideways_push(&setup, 3.0);
    let lib = Library::load();
    let (cv, pv) = (controller_vrs(), plant_vrs());
    let mut c = Coupled::new(&lib, &cv, &pv, &setup);
    // Run into the transition, then 50 steps further: the state holds a planned transition.
    let mut guard = 0;
    while !c.row().in_transition {
        c.run(&push, 1);
        guard += 1;
        assert!(guard < 2000, "no transition");
    }
    c.run(&push, 50);
    let k_saved = c.k;
    let at_save = c.row();
    let (sc, sp) = (c.ctrl.save(), c.plant.save());
    let first = c.run(&push, 300);
    assert!(first.iter().all(|r| r.in_transition), "still switching");

    assert_eq!(c.ctrl.restore(&sc), OK, "{}", c.ctrl.log.dump());
    assert_eq!(c.plant.restore(&sp), OK, "{}", c.plant.log.dump());
    assert_eq!(c.row(), at_save, "outputs right after the restore");
    c.k = k_saved;
    assert_eq!(c.run(&push, 300), first, "restored run differs");

    // Into instances that were only instantiated.
    let mut fresh = Coupled {
        ctrl: Instance::new(&lib, &cv.guid(), false),
        plant: Instance::new(&lib, &pv.guid(), false),
        cv: &cv,
        pv: &pv,
        k: k_saved,
    };
    assert_eq!(fresh.ctrl.restore(&sc), OK, "{}", fresh.ctrl.log.dump());
    assert_eq!(fresh.plant.restore(&sp), OK, "{}", fresh.plant.log.dump());
    assert_eq!(fresh.row(), at_save);
    assert_eq!(
        fresh.run(&push, 300),
        first,
        "run restored into fresh instances differs"
    );

    // A state saved before initialization restores too; a corrupted one is rejected.
    let g = Instance::new(&lib, &cv.guid(), false);
    let early = g.save();
    assert_eq!(g.restore(&early), OK, "{}", g.log.dump());
    let mut bad = sc.clone();
    let n = bad.len();
    bad.truncate(n - 10);
    assert_ne!(g.restore(&bad), OK);
}

/// An initialized controller with the given string parameters.
fn controller_with<'a>(lib: &'a Library, cv: &Vrs, strings: &[(&str, &str)], mode: i32) -> (Instance<'a>, i32) {
    let f = Instance::new(lib, &cv.guid(), true);
    for (name, value) in strings {
        assert_eq!(f.set_string(cv.vr(name), value), OK);
    }
    assert_eq!(f.set_integer(cv.vr("mode"), mode), OK);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter_init(), OK, "errors only at exit");
    let s = f.exit_init();
    (f, s)
}

#[test]
fn misuse_is_an_error_naming_the_problem() {
    let lib = Library::load();
    let cv = controller_vrs();

    // Unknown preset.
    let (f, s) = controller_with(&lib, &cv, &[("preset", "turbo")], 0);
    assert_eq!(s, ERROR);
    assert!(
        f.log
            .has(ERROR, &["preset", "turbo", "teach_in", "snap_in", "path_switch"]),
        "{}",
        f.log.dump()
    );

    // Missing, malformed and relative-without-resources tasks files.
    let (f, s) = controller_with(&lib, &cv, &[("tasks", "/nonexistent/tasks.json")], 0);
    assert_eq!(s, ERROR);
    assert!(
        f.log.has(ERROR, &["tasks", "/nonexistent/tasks.json", "cannot read"]),
        "{}",
        f.log.dump()
    );
    let (f, s) = controller_with(&lib, &cv, &[("tasks", "{\"paths\": [ nope ]}")], 0);
    assert_eq!(s, ERROR);
    assert!(f.log.has(ERROR, &["tasks", "JSON"]), "{}", f.log.dump());
    let (f, s) = controller_with(&lib, &cv, &[("tasks", "mine.json")], 0);
    assert_eq!(s, ERROR);
    assert!(
        f.log.has(ERROR, &["tasks", "mine.json", "relative", "resources"]),
        "{}",
        f.log.dump()
    );

    // Path Switch with one path: at initialization and as a mode change while running.
    let one = TaskFile::to_json(&TaskFile::parse(pathsnap_fmus::tasks::BUNDLED_TASKS).expect("bundled")[..1]);
    let (f, s) = controller_with(&lib, &cv, &[("tasks", &one)], 3);
    assert_eq!(s, ERROR);
    assert!(
        f.log.has(ERROR, &["Path Switch", "at least two paths"]),
        "{}",
        f.log.dump()
    );
    let q_ref = pathsnap_fmus::tasks::q_before_hole(1);
    let (f, s) = controller_with(&lib, &cv, &[("tasks", &one)], 1);
    assert_eq!(s, OK, "{}", f.log.dump());
    assert_eq!(f.set_reals(&cv.arr("q", 7), &q_ref), OK);
    assert_eq!(f.do_step(0.0, TICK), OK);
    // A mode change is staged when set and applied with the other changes of the
    // communication point at the next step: that step refuses it, nothing changes, and the
    // instance runs on.
    assert_eq!(f.set_integer(cv.vr("mode"), 3), OK);
    assert_eq!(f.do_step(TICK, TICK), ERROR);
    assert!(
        f.log.has(
            ERROR,
            &["refused, nothing changed", "Path Switch", "at least two paths"]
        ),
        "{}",
        f.log.dump()
    );
    assert_eq!(f.get_integer(cv.vr("mode")), 1, "the refused mode was dropped");

    // Too many paths.
    let nine = format!(
        "{{\"paths\": [{}]}}",
        (1..=9)
            .map(|i| format!(
                "{{\"type\": \"line\", \"name\": \"p{i}\", \"start\": [0.5, 0, {z}], \"end\": [0.6, 0, {z}], \
                 \"orientation\": {{\"euler_zyz_deg\": [0, 180, 0]}}}}",
                z = 0.1 * f64::from(i)
            ))
            .collect::<Vec<_>>()
            .join(",")
    );
    let (f, s) = controller_with(&lib, &cv, &[("tasks", &nine)], 0);
    assert_eq!(s, ERROR);
    assert!(f.log.has(ERROR, &["9 paths", "at most 8"]), "{}", f.log.dump());

    // Running instance: NaN input, unknown value reference, bad mode code, fixed parameter.
    let (f, s) = controller_with(&lib, &cv, &[("preset", "path_switch")], 3);
    assert_eq!(s, OK, "{}", f.log.dump());
    assert_eq!(f.get_integer(cv.vr("n_paths")), 3);
    assert_eq!(f.set_reals(&cv.arr("q", 7), &q_ref), OK);
    let q1 = [cv.vr("q[1]")];
    assert_eq!(f.set_reals(&q1, &[0.1]), OK);
    assert_eq!(f.set_reals(&q1, &[f64::NAN]), ERROR);
    assert!(f.log.has(ERROR, &["non-finite", "q[1]"]), "{}", f.log.dump());
    assert_eq!(f.get_reals(&q1), vec![0.1], "the rejected call changed nothing");
    assert_eq!(f.set_reals(&[99_999], &[1.0]), ERROR);
    assert!(f.log.has(ERROR, &["99999"]), "{}", f.log.dump());
    assert_eq!(f.set_integer(cv.vr("mode"), 7), ERROR);
    assert!(f.log.has(ERROR, &["mode", "7"]), "{}", f.log.dump());
    assert_eq!(f.set_string(cv.vr("tasks"), "other.json"), ERROR);
    assert!(f.log.has(ERROR, &["tasks", "fixed"]), "{}", f.log.dump());
    assert_eq!(
        f.set_reals(&[cv.vr("tau[1]")], &[1.0]),
        ERROR,
        "outputs are not settable"
    );
    assert_eq!(f.do_step(0.0, TICK), OK, "the rejected calls left the instance usable");

    // Tunable gains: a valid change applies, an invalid one is refused at the next step,
    // naming the value and the bound, and leaves the gain as it was.
    assert_eq!(f.set_reals(&[cv.vr("k_t")], &[800.0]), OK, "{}", f.log.dump());
    assert_eq!(f.do_step(TICK, TICK), OK);
    assert_eq!(f.set_reals(&[cv.vr("switch_b_th")], &[1.5]), OK);
    assert_eq!(f.do_step(2.0 * TICK, TICK), ERROR);
    assert!(
        f.log.has(ERROR, &["switch.b_th", "1.5", "0 < b_th < 1"]),
        "{}",
        f.log.dump()
    );
    assert_eq!(
        f.get_reals(&[cv.vr("switch_b_th")]),
        vec![-1.0],
        "back to the preset's value"
    );
    // (After fmi2Error FMI lets a master go on only through a saved FMU state.)

    // A mode and a preset set in either order are one change: from Path Switch to the
    // Orientation Snap with the teach-in parameters (Path Switch with teach-in, or the
    // Orientation Snap with the Path Switch parameters, would each be refused alone).
    let (f, s) = controller_with(&lib, &cv, &[("preset", "path_switch")], 3);
    assert_eq!(s, OK, "{}", f.log.dump());
    assert_eq!(f.set_reals(&cv.arr("q", 7), &q_ref), OK);
    assert_eq!(f.do_step(0.0, TICK), OK);
    assert_eq!(f.set_string(cv.vr("preset"), "teach_in"), OK, "{}", f.log.dump());
    assert_eq!(f.set_integer(cv.vr("mode"), 2), OK);
    assert_eq!(f.do_step(TICK, TICK), OK, "{}", f.log.dump());
    assert_eq!(f.set_integer(cv.vr("mode"), 3), OK);
    assert_eq!(f.set_string(cv.vr("preset"), "path_switch"), OK);
    assert_eq!(f.do_step(2.0 * TICK, TICK), OK, "{}", f.log.dump());
    // An unknown preset is refused when set.
    assert_eq!(f.set_string(cv.vr("preset"), "turbo"), ERROR);
    assert!(f.log.has(ERROR, &["preset", "turbo"]), "{}", f.log.dump());
}

#[test]
fn tasks_and_presets_resolve_relative_to_the_resources_directory() {
    let dir = std::env::temp_dir().join(format!("pathsnap_controller_res_{}", std::process::id()));
    std::fs::create_dir_all(dir.join("presets")).expect("dir");
    let all = TaskFile::parse(pathsnap_fmus::tasks::BUNDLED_TASKS).expect("bundled");
    std::fs::write(dir.join("two.json"), TaskFile::to_json(&all[1..])).expect("write");
    for (name, data) in pathsnap_fmus::tasks::preset_files() {
        std::fs::write(dir.join(name.trim_start_matches("resources/")), data).expect("write preset");
    }
    let uri = format!("file://{}", dir.display());
    let lib = Library::load();
    let cv = controller_vrs();
    let run = |tasks: &str, preset: &str| -> (i32, Vec<f64>) {
        let f = Instance::with_resources(&lib, &cv.guid(), false, Some(&uri));
        assert_eq!(f.set_string(cv.vr("tasks"), tasks), OK);
        assert_eq!(f.set_string(cv.vr("preset"), preset), OK);
        assert_eq!(f.set_integer(cv.vr("mode"), 3), OK);
        assert_eq!(f.enter_init(), OK);
        assert_eq!(f.exit_init(), OK, "{}", f.log.dump());
        let q = pathsnap_fmus::tasks::q_before_hole(1);
        assert_eq!(f.set_reals(&cv.arr("q", 7), &q), OK);
        for k in 0..20 {
            assert_eq!(f.do_step(k as f64 * TICK, TICK), OK, "{}", f.log.dump());
        }
        (f.get_integer(cv.vr("n_paths")), f.get_reals(&cv.arr("tau", 7)))
    };
    let (n, tau_named) = run("two.json", "path_switch");
    assert_eq!(n, 2);
    let (_, tau_file) = run("two.json", "presets/path_switch.json");
    assert_eq!(tau_named, tau_file, "the preset file is the preset");
    let (n, _) = run("", "snap_in");
    assert_eq!(n, 3, "empty = the bundled tasks");
    let abs = dir.join("two.json");
    let (n, _) = run(abs.to_str().expect("utf-8"), "snap_in");
    assert_eq!(n, 2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_archive_carries_the_tasks_file_and_the_presets() {
    let def = pathsnap_fmus::fmus()
        .into_iter()
        .find(|d| d.model_identifier == "pathsnap_controller")
        .expect("the controller is packed");
    let files = def.archive_files();
    let names: Vec<&str> = files.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(
        names,
        [
            "resources/tasks_drilling.json",
            "resources/presets/teach_in.json",
            "resources/presets/snap_in.json",
            "resources/presets/path_switch.json"
        ]
    );
    assert_eq!(files[0].1, pathsnap_fmus::tasks::BUNDLED_TASKS.as_bytes());
}

/// The controller's outputs for a recorded input sequence, one instance.
fn inputs_of(setup: &CosimSetup, steps: usize) -> Vec<[Vec<f64>; 3]> {
    let push = sideways_push(setup, steps as f64 * TICK);
    let mut n = NativeCosim::new(setup).expect("native");
    (0..steps)
        .map(|k| {
            let o = *n.plant.output();
            n.step(push.at(k as f64 * TICK)).expect("step");
            [o.q, o.qd, o.tau_ext].map(|v| v.as_slice().to_vec())
        })
        .collect()
}

fn init_controller<'a>(lib: &'a Library, cv: &Vrs, setup: &CosimSetup) -> Instance<'a> {
    let f = Instance::new(lib, &cv.guid(), false);
    assert_eq!(f.set_string(cv.vr("preset"), &setup.preset_name()), OK);
    assert_eq!(f.set_integer(cv.vr("mode"), setup.mode), OK);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK, "{}", f.log.dump());
    f
}

fn controller_step(f: &Instance<'_>, cv: &Vrs, k: usize, u: &[Vec<f64>; 3]) -> Vec<f64> {
    for (name, v) in ["q", "dq", "tau_ext"].iter().zip(u) {
        assert_eq!(f.set_reals(&cv.arr(name, 7), v), OK);
    }
    assert_eq!(f.do_step(k as f64 * TICK, TICK), OK, "{}", f.log.dump());
    let mut out = f.get_reals(&cv.arr("tau", 7));
    out.extend(f.get_reals(&cv.arr("mu", MAX_PATHS)));
    out.extend(f.get_reals(&cv.arr("belief", MAX_PATHS)));
    out.extend(f.get_reals(&cv.arr("f_est", 6)));
    out
}

#[test]
fn two_instances_stepping_in_turn_equal_each_alone() {
    let steps = 1200;
    let a_setup = CosimSetup::default();
    let b_setup = CosimSetup {
        mode: 1,
        q0: pathsnap_fmus::tasks::q_before_hole(0),
        ..CosimSetup::default()
    };
    let (ua, ub) = (inputs_of(&a_setup, steps), inputs_of(&b_setup, steps));
    let lib = Library::load();
    let cv = controller_vrs();
    let alone = |setup: &CosimSetup, u: &[[Vec<f64>; 3]]| -> Vec<Vec<f64>> {
        let f = init_controller(&lib, &cv, setup);
        u.iter()
            .enumerate()
            .map(|(k, u)| controller_step(&f, &cv, k, u))
            .collect()
    };
    let (a_alone, b_alone) = (alone(&a_setup, &ua), alone(&b_setup, &ub));
    let (fa, fb) = (
        init_controller(&lib, &cv, &a_setup),
        init_controller(&lib, &cv, &b_setup),
    );
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for k in 0..steps {
        a.push(controller_step(&fa, &cv, k, &ua[k]));
        b.push(controller_step(&fb, &cv, k, &ub[k]));
    }
    assert!(a == a_alone, "instance A differs when B steps in turn");
    assert!(b == b_alone, "instance B differs when A steps in turn");
    assert_ne!(a, b);
}

fn rss_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = s.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4)
}

#[test]
fn three_hundred_instantiate_free_cycles() {
    let lib = Library::load();
    let cv = controller_vrs();
    let setup = CosimSetup::default();
    let q = setup.q0;
    let mut first_tau = None;
    let mut rss_after_warmup = None;
    for i in 0..300 {
        let f = init_controller(&lib, &cv, &setup);
        assert_eq!(f.set_reals(&cv.arr("q", 7), &q), OK);
        assert_eq!(f.do_step(0.0, 2.0 * TICK), OK);
        let tau = f.get_reals(&cv.arr("tau", 7));
        assert_eq!(*first_tau.get_or_insert_with(|| tau.clone()), tau, "cycle {i}");
        assert_eq!(f.terminate(), OK);
        drop(f);
        if i == 20 {
            rss_after_warmup = rss_kib();
        }
    }
    if let (Some(a), Some(b)) = (rss_after_warmup, rss_kib()) {
        eprintln!("300 cycles: RSS after 20 cycles {a} KiB, after 300 {b} KiB");
        assert!(b < a + 32 * 1024, "memory grows: {a} -> {b} KiB");
    }
}

#[test]
fn a_controller_snapshot_restores_a_fresh_controller_bit_for_bit() {
    // Native, without the FMU: the control API the FMU state rests on.
    let setup = CosimSetup::default();
    let push = sideways_push(&setup, 2.0);
    let mut n = NativeCosim::new(&setup).expect("native");
    for k in 0..900 {
        n.step(push.at(k as f64 * TICK)).expect("step");
    }
    assert!(n.controller.signals().in_transition, "the snapshot holds a transition");
    let mut blob = Vec::new();
    ciborium::ser::into_writer(&n.controller.snapshot(), &mut blob).expect("encode");
    let snap: pathsnap_control::ControllerSnapshot<7> = ciborium::de::from_reader(blob.as_slice()).expect("decode");
    let mut fresh =
        pathsnap_fmus::controller::default_controller("snap_in", pathsnap_control::Mode::GravityCompensation)
            .expect("controller");
    fresh.restore(&snap).expect("restore");
    let encode = |c: &pathsnap_control::Controller<7>| {
        let mut b = Vec::new();
        ciborium::ser::into_writer(&c.snapshot(), &mut b).expect("encode");
        b
    };
    assert_eq!(
        encode(&fresh),
        blob,
        "restored state equals the saved one (NaN signals included)"
    );
    for k in 900..1200 {
        let o = *n.plant.output();
        let input = pathsnap_control::ControllerInput {
            q: o.q,
            qd: o.qd,
            tau_ext: o.tau_ext,
        };
        let tau = *fresh.step(&input).expect("fresh step");
        n.step(push.at(k as f64 * TICK)).expect("step");
        assert_eq!(tau, *n.controller.tau(), "step {k}");
    }
    assert_eq!(encode(&fresh), encode(&n.controller));

    // A snapshot of another controller shape is rejected, changing nothing.
    let mut other = pathsnap_control::Controller::new(
        n.controller.model().clone(),
        pathsnap_control::Preset::SnapIn.params(),
        n.controller.paths()[..2].to_vec(),
        pathsnap_control::Mode::SnapIn,
    )
    .expect("two paths");
    let before = encode(&other);
    let err = other
        .restore(&snap)
        .expect_err("3-path snapshot into a 2-path controller");
    assert!(err.to_string().contains("snapshot.warm"), "{err}");
    assert_eq!(encode(&other), before);
}

/// The FMU state fixture: a version-3 state saved by a controller FMU in a Path Switch
/// transition (a `k_t` override set), and the inputs and outputs of the ticks that followed
/// it in that run (one line per tick: q, dq, tau_ext, then tau, mu, belief, f_est, each
/// `f64` as the 16 hex digits of its bits).
const STATE_FIXTURE: &str = "tests/fixtures/controller_state_v3.bin";
const STATE_FIXTURE_RUN: &str = "tests/fixtures/controller_state_v3_run.txt";
/// Ticks of the fixture run before the save and after it.
const FIXTURE_TICKS: (usize, usize) = (900, 60);

fn fixture_controller<'a>(lib: &'a Library, cv: &Vrs) -> Instance<'a> {
    let setup = CosimSetup::default();
    let f = Instance::new(lib, &cv.guid(), false);
    assert_eq!(f.set_string(cv.vr("preset"), &setup.preset_name()), OK);
    assert_eq!(f.set_integer(cv.vr("mode"), setup.mode), OK);
    assert_eq!(f.set_reals(&[cv.vr("k_t")], &[900.0]), OK);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter_init(), OK);
    assert_eq!(f.exit_init(), OK, "{}", f.log.dump());
    f
}

fn fixture_path(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Writes the fixture: `cargo test -p pathsnap-fmus --test controller_fmu -- --ignored
/// write_the_state_fixture` (only when the state format changes on purpose; the test below
/// then checks the new version, and the old fixture stays as the test of reading it).
#[test]
#[ignore = "writes tests/fixtures/controller_state_v3*"]
fn write_the_state_fixture() {
    let (before, after) = FIXTURE_TICKS;
    let inputs = inputs_of(&CosimSetup::default(), before + after);
    let lib = Library::load();
    let cv = controller_vrs();
    let f = fixture_controller(&lib, &cv);
    for (k, u) in inputs[..before].iter().enumerate() {
        controller_step(&f, &cv, k, u);
    }
    assert!(f.get_bool(cv.vr("in_transition")), "the state holds a transition");
    let state = f.save();
    let mut run = String::new();
    for (k, u) in inputs.iter().enumerate().skip(before) {
        let out = controller_step(&f, &cv, k, u);
        let line: Vec<String> = u
            .concat()
            .iter()
            .chain(&out)
            .map(|x| format!("{:016x}", x.to_bits()))
            .collect();
        run.push_str(&line.join(" "));
        run.push('\n');
    }
    std::fs::create_dir_all(fixture_path("tests/fixtures")).expect("fixtures dir");
    std::fs::write(fixture_path(STATE_FIXTURE), state).expect("write the state");
    std::fs::write(fixture_path(STATE_FIXTURE_RUN), run).expect("write the run");
}

#[test]
fn a_saved_version_3_state_continues_bit_for_bit_like_the_run_that_saved_it() {
    let state = std::fs::read(fixture_path(STATE_FIXTURE)).expect("the state fixture");
    let run = std::fs::read_to_string(fixture_path(STATE_FIXTURE_RUN)).expect("the run fixture");
    let lib = Library::load();
    let cv = controller_vrs();
    let f = Instance::new(&lib, &cv.guid(), false);
    assert_eq!(f.restore(&state), OK, "{}", f.log.dump());
    assert_eq!(
        f.get_reals(&[cv.vr("k_t")]),
        vec![900.0],
        "the override travels with the state"
    );
    assert!(f.get_bool(cv.vr("in_transition")));
    let (before, after) = FIXTURE_TICKS;
    let lines: Vec<&str> = run.lines().collect();
    assert_eq!(lines.len(), after);
    for (j, line) in lines.iter().enumerate() {
        let bits: Vec<f64> = line
            .split(' ')
            .map(|h| f64::from_bits(u64::from_str_radix(h, 16).expect("hex")))
            .collect();
        let (u, want) = bits.split_at(21);
        let u = [u[..7].to_vec(), u[7..14].to_vec(), u[14..].to_vec()];
        let got = controller_step(&f, &cv, before + j, &u);
        let same = got.len() == want.len() && got.iter().zip(want).all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same, "tick {}: restored {got:?}, saved run {want:?}", before + j);
    }
}
