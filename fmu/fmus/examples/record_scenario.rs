//! Runs a scenario natively and writes what the plant and controller FMUs need to replay it
//! ([`pathsnap_fmus::replay`]): `setup.json` (how to configure the two FMUs like the cell),
//! `wrench.csv` (the operator + drill wrench, mode and follow_path of every step) and
//! `tcp.csv` (the native TCP pose at every communication point).
//!
//! ```text
//! cargo run -p pathsnap-fmus --example record_scenario -- --out DIR [SCENARIO.rhai]
//!     [--set 'A=1;B=2'] [--seed N]
//! python3 examples/fmpy_cosim.py --fmu-dir out/fmu --replay DIR
//! ```
//!
//! Default scenario: `scenarios/path_switch_drilling.rhai` of this repository.

use std::path::PathBuf;
use std::process::ExitCode;

use pathsnap_fmus::cell::DEFAULT_SCENARIO;
use pathsnap_fmus::replay::record;

fn main() -> ExitCode {
    let mut scenario = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(DEFAULT_SCENARIO);
    let (mut set, mut seed, mut out) = (String::new(), 0u64, None::<PathBuf>);
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let parsed: Result<(), String> = (|| {
            let mut value = || args.next().ok_or_else(|| format!("{flag} needs a value"));
            match flag.as_str() {
                "--set" => set = value()?,
                "--seed" => seed = value()?.parse().map_err(|e| format!("--seed: {e}"))?,
                "--out" => out = Some(PathBuf::from(value()?)),
                f if !f.starts_with("--") => scenario = PathBuf::from(f),
                f => return Err(format!("unknown option {f}")),
            }
            Ok(())
        })();
        if let Err(e) = parsed {
            eprintln!("record_scenario: {e}");
            return ExitCode::from(2);
        }
    }
    let scenario = scenario.canonicalize().unwrap_or(scenario);
    let Some(out) = out else {
        eprintln!("record_scenario: --out DIR is required");
        return ExitCode::from(2);
    };
    let rec = match record(&scenario, &set, seed) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("record_scenario: {e}");
            return ExitCode::from(1);
        }
    };
    if let Err(e) = rec.write(&out) {
        eprintln!("record_scenario: {e}");
        return ExitCode::from(1);
    }
    eprintln!(
        "record_scenario: {} steps of {} ({}) written to {}",
        rec.steps.len(),
        scenario.display(),
        rec.report.summary.outcome,
        out.display()
    );
    ExitCode::SUCCESS
}
