//! Test helper: runs a scenario *natively* exactly as `pathsnap_cell.fmu` runs it
//! ([`pathsnap_fmus::cell::run_native`]: `Scenario::run` with a step hook collecting the cell
//! FMU's outputs after every step) and prints CSV: `step,time` and every output of the cell FMU
//! in the order of its variable table (Integers and Booleans as numbers), one row at t = 0 and
//! after every `--every`-th step, plus the last row. Numbers are printed in Rust's shortest
//! round-trip form, so a parser gets the exact doubles back.
//!
//! ```text
//! cargo run -p pathsnap-fmus --example native_cell_run -- [SCENARIO.rhai] [--set 'A=1;B=2']
//!     [--seed N] [--stop-time T] [--every K]
//! ```
//!
//! Defaults: the cell FMU's default scenario (`scenarios/path_switch_drilling.rhai` of this
//! repository), no overrides, seed 0, until the script ends, every step. `--stop-time T` stops
//! after `round(T / 1 ms)` steps, as a master that terminates the FMU at `T`.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;

use pathsnap_fmus::cell::{run_native, CellOutputs, DEFAULT_SCENARIO};
use pathsnap_fmus::controller::TICK;

struct Args {
    scenario: PathBuf,
    set: String,
    seed: u64,
    stop_steps: Option<u64>,
    every: usize,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        scenario: PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .join(DEFAULT_SCENARIO),
        set: String::new(),
        seed: 0,
        stop_steps: None,
        every: 1,
    };
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{flag} needs a value"));
        match flag.as_str() {
            "--set" => a.set = value()?,
            "--seed" => a.seed = value()?.parse().map_err(|e| format!("--seed: {e}"))?,
            "--stop-time" => {
                let t: f64 = value()?.parse().map_err(|e| format!("--stop-time: {e}"))?;
                if !(t.is_finite() && t >= 0.0) {
                    return Err(format!("--stop-time {t}: expected a time >= 0"));
                }
                a.stop_steps = Some((t / TICK).round() as u64);
            }
            "--every" => {
                a.every = value()?.parse().map_err(|e| format!("--every: {e}"))?;
                if a.every == 0 {
                    return Err("--every must be at least 1".into());
                }
            }
            f if !f.starts_with("--") => a.scenario = PathBuf::from(f),
            f => return Err(format!("unknown option {f}")),
        }
    }
    Ok(a)
}

fn row(out: &mut String, k: usize, o: &CellOutputs) {
    let _ = write!(out, "{k},{}", k as f64 * TICK);
    for (_, v) in o.named_values() {
        let _ = write!(out, ",{v}");
    }
    out.push('\n');
}

fn main() -> std::process::ExitCode {
    let args = match parse_args() {
        Ok(a) => a,
        Err(e) => {
            eprintln!("native_cell_run: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    let run = match run_native(&args.scenario, &args.set, args.seed, args.stop_steps) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("native_cell_run: {e}");
            return std::process::ExitCode::from(2);
        }
    };
    let names: Vec<String> = CellOutputs::initial()
        .named_values()
        .into_iter()
        .map(|(n, _)| n)
        .collect();
    let mut out = format!("step,time,{}\n", names.join(","));
    let last = run.rows.len().saturating_sub(1);
    for (k, o) in run.rows.iter().enumerate() {
        if k % args.every == 0 || k == last {
            row(&mut out, k, o);
        }
    }
    if std::io::stdout().write_all(out.as_bytes()).is_err() {
        return std::process::ExitCode::from(1);
    }
    if let Some(e) = &run.report.error {
        eprintln!("native_cell_run: the run ended with: {e}");
    }
    std::process::ExitCode::SUCCESS
}
