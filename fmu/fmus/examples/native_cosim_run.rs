//! Test helper: runs the *native* plant and controller coupled exactly as
//! `examples/fmpy_cosim.py` couples `pathsnap_plant.fmu` and `pathsnap_controller.fmu`
//! ([`pathsnap_fmus::cosim`]: per 1 ms tick the controller steps with the plant's current
//! outputs, then the plant steps with that torque and the wrench of that step), and prints CSV
//! with one row per tick (t = 0 included):
//!
//! `time,tcp_pos[1..3],tcp_quat[1..4],q[1..7],tau[1..7],active_path,in_transition,mu[1..n],belief[1..n]`
//!
//! (`tcp_*` and `q` of the plant, the rest the controller FMU's outputs; `n` = number of task
//! paths). Numbers are printed in Rust's shortest round-trip form, so a parser gets the exact
//! doubles back.
//!
//! ```text
//! cargo run -p pathsnap-fmus --example native_cosim_run -- [--mode 3] [--duration 3]
//!     [--wrench WRENCH.csv] [--preset NAME|auto] [--follow-path 1] [--q0 Q1,..,Q7 (rad)]
//! ```
//!
//! Defaults: Path Switch (mode 3), 3 s, no wrench, the thesis's preset for the mode, the
//! reference pose 4 cm before hole 2. The wrench CSV has rows `t,fx,fy,fz,tx,ty,tz` (header
//! optional), each held from its time on.

use std::fmt::Write as _;
use std::io::Write as _;

use pathsnap_fmus::controller::TICK;
use pathsnap_fmus::cosim::{CosimSetup, NativeCosim, WrenchSchedule};

fn parse_args() -> Result<(CosimSetup, f64, WrenchSchedule), String> {
    let mut setup = CosimSetup::default();
    let mut duration = 3.0;
    let mut wrench = WrenchSchedule::default();
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or_else(|| format!("{flag} needs a value"));
        let num = |s: String| s.parse::<f64>().map_err(|e| format!("{s:?}: {e}"));
        match flag.as_str() {
            "--mode" => setup.mode = value()?.parse().map_err(|e| format!("--mode: {e}"))?,
            "--follow-path" => setup.follow_path = value()?.parse().map_err(|e| format!("--follow-path: {e}"))?,
            "--duration" => duration = num(value()?)?,
            "--preset" => {
                let p = value()?;
                setup.preset = if p == "auto" { String::new() } else { p };
            }
            "--wrench" => {
                let path = value()?;
                let text = std::fs::read_to_string(&path).map_err(|e| format!("{path}: {e}"))?;
                wrench = WrenchSchedule::parse_csv(&text).map_err(|e| format!("{path}: {e}"))?;
            }
            "--q0" => {
                let v: Vec<f64> = value()?
                    .split(',')
                    .map(|s| num(s.trim().to_string()))
                    .collect::<Result<_, _>>()?;
                setup.q0 = v
                    .try_into()
                    .map_err(|v: Vec<f64>| format!("--q0: {} values, expected 7", v.len()))?;
            }
            other => return Err(format!("unknown argument {other:?} (see the example's docs)")),
        }
    }
    Ok((setup, duration, wrench))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (setup, duration, wrench) = parse_args()?;
    let mut sim = NativeCosim::new(&setup)?;
    let n = sim.controller.paths().len();
    fn names(p: &'static str, k: usize) -> impl Iterator<Item = String> {
        (1..=k).map(move |i| format!("{p}[{i}]"))
    }
    let header: Vec<String> = std::iter::once("time".to_string())
        .chain(names("tcp_pos", 3))
        .chain(names("tcp_quat", 4))
        .chain(names("q", 7))
        .chain(names("tau", 7))
        .chain(["active_path".to_string(), "in_transition".to_string()])
        .chain(names("mu", n))
        .chain(names("belief", n))
        .collect();
    let mut out = header.join(",") + "\n";
    let row = |sim: &NativeCosim, out: &mut String| {
        let (p, quat) = sim.tcp();
        let o = sim.last();
        let mut cols = vec![sim.time()];
        cols.extend_from_slice(&p);
        cols.extend_from_slice(&quat);
        cols.extend_from_slice(sim.plant.output().q.as_slice());
        let s = o.map(|c| c.signals());
        cols.extend((0..7).map(|i| o.map_or(0.0, |c| c.tau()[i])));
        cols.push(s.and_then(|s| s.active_path()).map_or(0.0, |a| a as f64 + 1.0));
        cols.push(f64::from(u8::from(s.is_some_and(|s| s.switching()))));
        cols.extend((0..n).map(|i| s.map_or(0.0, |s| s.path_weight(i))));
        cols.extend((0..n).map(|i| s.map_or(0.0, |s| s.path_belief(i))));
        let line: Vec<String> = cols.iter().map(|x| format!("{x:?}")).collect();
        let _ = writeln!(out, "{}", line.join(","));
    };
    row(&sim, &mut out);
    for k in 0..(duration / TICK).round() as usize {
        sim.step(wrench.at(k as f64 * TICK))?;
        row(&sim, &mut out);
    }
    std::io::stdout().lock().write_all(out.as_bytes())?;
    Ok(())
}
