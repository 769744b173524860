//! The long soak: a random operator uses the cell for a long time (default one simulated
//! hour), changing modes, presets, gains and feedback at random moments; prints the steps, the
//! largest per-step torque change (and the largest beyond the operator's own feed-through), the
//! closest joint margin and the wall time.
//!
//! `cargo run --release -p pathsnap-sim --example soak -- [SECONDS] [SEED] [REPEAT]`
//!
//! With REPEAT > 1 the same (deterministic) soak runs REPEAT times and the step-time figures
//! take each step's fastest run: what the step costs, without the time the operating system
//! took the core away (preemption on a loaded, non-real-time kernel). The raw figures of the
//! first run are printed too.

use rand::SeedableRng;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let secs: f64 = args.get(1).map_or(Ok(3600.0), |s| s.parse())?;
    let seed: u64 = args.get(2).map_or(Ok(1), |s| s.parse())?;
    let repeat: usize = args.get(3).map_or(Ok(1), |s| s.parse())?;
    let mut fastest: Vec<u64> = Vec::new();
    for run in 0..repeat.max(1) {
        let step_ns = soak(secs, seed, run == 0)?;
        if run == 0 {
            let (median, p999, worst) = pathsnap_sim::soak::percentiles(&mut step_ns.clone());
            println!(
                "controller step (raw wall time): median {:.2} us, 99.9 % {:.2} us, worst {:.2} us",
                median as f64 / 1e3,
                p999 as f64 / 1e3,
                worst as f64 / 1e3
            );
            fastest = step_ns;
        } else {
            pathsnap_sim::soak::fastest_of(&mut fastest, &step_ns)?;
        }
    }
    if repeat > 1 {
        let (median, p999, worst) = pathsnap_sim::soak::percentiles(&mut fastest);
        println!(
            "controller step (fastest of {repeat} runs per step): median {:.2} us, 99.9 % {:.2} us, worst {:.2} us",
            median as f64 / 1e3,
            p999 as f64 / 1e3,
            worst as f64 / 1e3
        );
    }
    Ok(())
}

/// One soak; prints its figures when `report`, returns every controller step's wall time [ns].
fn soak(secs: f64, seed: u64, report: bool) -> Result<Vec<u64>, Box<dyn std::error::Error>> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    // Free space: the panels are left out (contact is the drilling experiments' subject; a
    // drill rammed into wood with the spindle off is a stiff wall, whose rebound no smooth law
    // keeps within 1 Nm per step).
    let config = pathsnap_sim::CellConfig {
        seed,
        panels: Vec::new(),
        ..pathsnap_sim::CellConfig::default()
    };
    let mut cell = pathsnap_sim::Cell::new(config)?;
    let mut stats = pathsnap_sim::soak::SoakStats {
        time_steps: true,
        ..pathsnap_sim::soak::SoakStats::new()
    };
    if let Ok(w) = std::env::var("SOAK_DUMP") {
        let v: Vec<f64> = w.split(',').filter_map(|x| x.parse().ok()).collect();
        if v.len() == 2 {
            stats.dump = Some((v[0], v[1]));
        }
    }
    let mut last = None;
    let started = std::time::Instant::now();
    let mut actions = 0u64;
    let mut worst_at = (0.0, None);
    let verbose = report && std::env::var_os("SOAK_VERBOSE").is_some();
    let mut history: Vec<(f64, pathsnap_sim::soak::Action)> = Vec::new();
    while cell.t() < secs {
        let a = pathsnap_sim::soak::random_action(&mut rng);
        let before = (stats.max_excess_step, stats.min_joint_margin_deg);
        let t0 = cell.t();
        history.push((t0, a));
        pathsnap_sim::soak::apply(&mut cell, &a, 0.2, &mut stats, &mut last)?;
        if stats.max_excess_step > before.0 {
            worst_at = (cell.t(), Some(a));
        }
        if verbose && (stats.max_excess_step > before.0.max(1.0) || stats.min_joint_margin_deg < before.1.min(1.0)) {
            println!(
                "t {t0:.3}..{:.3}: step {:.2} Nm, margin {:.2} deg, mode {} after:",
                cell.t(),
                stats.max_excess_step,
                stats.min_joint_margin_deg,
                cell.controller().mode()
            );
            for (t, h) in history.iter().rev().take(6).rev() {
                println!("    {t:8.3} {h:?}");
            }
            for e in cell.events().iter().rev().take(6).rev() {
                println!("    event {:8.3} {}", e.t, e.message);
            }
        }
        actions += 1;
    }
    let wall = started.elapsed().as_secs_f64();
    if !report {
        return Ok(stats.step_ns);
    }
    println!(
        "soak: {:.0} s simulated, {} steps, {actions} actions, {} changes ({} refused), seed {seed}",
        stats.sim_time, stats.steps, stats.changes, stats.refusals
    );
    println!(
        "largest per-step torque change {:.3} Nm; beyond the operator's feed-through {:.3} Nm (at t = {:.3} s, during the action ending at {:.1} s: {:?})",
        stats.max_torque_step, stats.max_excess_step, stats.worst_t, worst_at.0, worst_at.1
    );
    println!(
        "closest joint margin {:.2} deg; wall time {wall:.1} s ({:.0}x real time)",
        stats.min_joint_margin_deg,
        stats.sim_time / wall
    );
    Ok(stats.step_ns)
}
