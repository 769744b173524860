//! The cell FMU's worker threads over the FMI life cycle: every `fmi2FreeInstance`,
//! `fmi2Terminate` and `fmi2Reset` stops and joins the instance's worker, promptly, also while
//! the scenario is in the middle of a run. One test in its own process, so that the threads
//! counted (by name, in `/proc/self/task`) are its own.

mod support;

use std::path::Path;
use std::time::{Duration, Instant};

use pathsnap_fmu::ModelSpec;
use pathsnap_fmus::cell::WORKER_THREAD_NAME;
use pathsnap_fmus::CellFmu;
use support::{Instance, Library, OK};

/// Live threads of this process named like the cell FMU's workers.
fn workers() -> usize {
    let Ok(tasks) = std::fs::read_dir("/proc/self/task") else {
        return 0;
    };
    tasks
        .filter_map(Result::ok)
        .filter(|t| std::fs::read_to_string(t.path().join("comm")).is_ok_and(|c| c.trim_end() == WORKER_THREAD_NAME))
        .count()
}

/// [`workers`] once it equals `expected`, or after 2 s. A joined thread has returned from
/// its function, but the kernel removes its `/proc/self/task` entry a moment later (the
/// joiner is woken during the thread's exit, before the task is released), so a count taken
/// right after the join can still see it; a worker that was not joined stays for good.
fn workers_settled(expected: usize) -> usize {
    let deadline = Instant::now() + Duration::from_secs(2);
    loop {
        let n = workers();
        if n == expected || Instant::now() > deadline {
            return n;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn workers_are_joined_at_free_terminate_and_reset() {
    if !Path::new("/proc/self/task").is_dir() {
        eprintln!("no /proc/self/task: thread counting skipped");
        return;
    }
    let lib = Library::load();
    let spec = ModelSpec::of::<CellFmu>().expect("valid cell FMU");
    let vr = |n: &str| spec.vr_of(n).expect("variable");
    // Absolute path of a repository scenario (no resources directory needed).
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/regression/switch.rhai");
    let scenario = scenario.display().to_string();
    let start = |f: &Instance<'_>| {
        assert_eq!(f.set_string(vr("scenario"), &scenario), OK);
        assert_eq!(f.setup(0.0), OK);
        assert_eq!(f.enter_init(), OK);
        assert_eq!(f.exit_init(), OK, "{}", f.log.dump());
    };
    assert_eq!(workers_settled(0), 0);
    let mut slowest = Duration::ZERO;
    for cycle in 0..20 {
        let f = Instance::new(&lib, spec.guid(), false);
        start(&f);
        assert_eq!(workers_settled(1), 1, "cycle {cycle}: one worker while running");
        for k in 0..(10 * cycle) {
            assert_eq!(f.do_step(k as f64 * 1e-3, 1e-3), OK);
        }
        let t = Instant::now();
        drop(f); // fmi2FreeInstance with the worker waiting inside its step hook
        slowest = slowest.max(t.elapsed());
        assert_eq!(
            workers_settled(0),
            0,
            "cycle {cycle}: the worker was joined by fmi2FreeInstance"
        );
    }
    println!("20 instantiate/free cycles: slowest fmi2FreeInstance {slowest:?}");
    assert!(slowest < Duration::from_secs(2), "free took {slowest:?}");

    let f = Instance::new(&lib, spec.guid(), false);
    start(&f);
    assert_eq!(f.do_step(0.0, 0.5), OK);
    assert_eq!(f.terminate(), OK);
    assert_eq!(workers_settled(0), 0, "joined by fmi2Terminate");
    assert_eq!(f.reset(), OK);
    start(&f);
    assert_eq!(workers_settled(1), 1);
    assert_eq!(f.reset(), OK);
    assert_eq!(workers_settled(0), 0, "joined by fmi2Reset");
    // Freed in initialization mode (no worker yet) and after a failed initialization.
    assert_eq!(f.set_string(vr("set"), "nonsense"), OK);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter_init(), OK);
    assert_ne!(f.exit_init(), OK);
    assert_eq!(workers_settled(0), 0, "no worker left by a failed initialization");
    drop(f);
    let bad_script = std::env::temp_dir().join(format!("pathsnap_cell_threads_{}.rhai", std::process::id()));
    std::fs::write(&bad_script, "run(0.01);\nlet x = ;\n").expect("write");
    let f = Instance::new(&lib, spec.guid(), false);
    assert_eq!(f.set_string(vr("scenario"), &bad_script.display().to_string()), OK);
    assert_eq!(f.setup(0.0), OK);
    assert_eq!(f.enter_init(), OK);
    assert_ne!(f.exit_init(), OK);
    assert_eq!(
        workers_settled(0),
        0,
        "no worker left by a script that does not compile"
    );
    drop(f);
    assert_eq!(workers_settled(0), 0);
}
