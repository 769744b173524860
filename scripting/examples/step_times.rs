//! The controller's step time over a whole scenario (default: the Path Switch drilling
//! experiment): median, 99.9th percentile and worst case of `Controller::step`, measured
//! inside the running cell. A 1 kHz torque loop cares about the slowest step.
//!
//! `cargo run --release -p pathsnap-scripting --example step_times -- [SCENARIO.rhai] [REPEAT]`
//!
//! The scenario is deterministic, so it runs REPEAT times (default 5) and each step's fastest
//! run is taken as its cost: the raw figures of one run on a non-real-time kernel also hold
//! the time the operating system took the core away. Both are printed.

use std::cell::RefCell;
use std::rc::Rc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/path_switch_drilling.rhai").to_string());
    let repeat: usize = std::env::args().nth(2).map_or(Ok(5), |s| s.parse())?;
    let mut fastest: Vec<u64> = Vec::new();
    let mut name = String::new();
    for run in 0..repeat.max(1) {
        let (scenario, ns) = step_times(&path)?;
        name = scenario;
        if run == 0 {
            print_figures(
                &format!("{name}: {} steps; controller step, raw wall time", ns.len()),
                &mut ns.clone(),
            );
            fastest = ns;
        } else {
            pathsnap_sim::soak::fastest_of(&mut fastest, &ns)?;
        }
    }
    print_figures(
        &format!("{name}: controller step, fastest of {repeat} runs per step"),
        &mut fastest,
    );
    Ok(())
}

fn print_figures(what: &str, ns: &mut [u64]) {
    let (median, p999, worst) = pathsnap_sim::soak::percentiles(ns);
    println!(
        "{what}: median {:.2} us, 99.9 % {:.2} us, worst {:.2} us",
        median as f64 / 1e3,
        p999 as f64 / 1e3,
        worst as f64 / 1e3
    );
}

/// Runs the scenario once; its name and every controller step's wall time [ns].
fn step_times(path: &str) -> Result<(String, Vec<u64>), Box<dyn std::error::Error>> {
    let scenario = pathsnap_scripting::Scenario::load(std::path::Path::new(path))?;
    let times = Rc::new(RefCell::new(Vec::<u64>::with_capacity(70_000)));
    let sink = times.clone();
    let report = scenario.run(pathsnap_scripting::RunOptions {
        record: false,
        step_hook: Some(Box::new(move |cell| {
            sink.borrow_mut().push(cell.controller_step_ns());
            true
        })),
        ..pathsnap_scripting::RunOptions::default()
    })?;
    if let Some(e) = &report.error {
        return Err(e.to_string().into());
    }
    let ns = times.borrow().clone();
    Ok((report.summary.scenario.clone(), ns))
}
