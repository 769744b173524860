//! The controller's step time over a whole scenario (default: the Path Switch drilling
//! experiment): median, 99.9th percentile and worst case of `Controller::step`, measured
//! inside the running cell. A 1 kHz torque loop cares about the slowest step.
//!
//! `cargo run --release -p pathsnap-scripting --example step_times -- [SCENARIO.rhai]`

use std::cell::RefCell;
use std::rc::Rc;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let path = std::env::args()
        .nth(1)
        .unwrap_or_else(|| concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/path_switch_drilling.rhai").to_string());
    let scenario = pathsnap_scripting::Scenario::load(std::path::Path::new(&path))?;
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
    let mut ns = times.borrow().clone();
    let (median, p999, worst) = pathsnap_sim::soak::percentiles(&mut ns);
    println!(
        "{}: {} steps; controller step median {:.2} us, 99.9 % {:.2} us, worst {:.2} us",
        report.summary.scenario,
        ns.len(),
        median as f64 / 1e3,
        p999 as f64 / 1e3,
        worst as f64 / 1e3
    );
    Ok(())
}
