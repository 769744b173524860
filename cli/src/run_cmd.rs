//! `pathsnap run SCENARIO.rhai` and `pathsnap check SCENARIO.rhai`.
//!
//! `run` compiles the scenario, runs it (Ctrl-C stops it cleanly: the MCAP and summary are
//! still written), writes `DIR/run.mcap` and `DIR/summary.json`, prints a short summary and
//! exits 0 (every expectation held), 1 (one failed), 2 (invalid script or parameter, or the
//! run failed; the message names `file:line:column`) or 130 (interrupted). A progress line is
//! shown on stderr for runs longer than a second when stderr is a terminal.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::Duration;

use crate::live::{LiveServer, Pacer};
use crate::out::{errln, outln};
use clap::Args;
use pathsnap_scripting::{Override, Progress, RunOptions, RunReport, Scenario};
use pathsnap_sim::recording::Precision;

#[derive(Args, Debug)]
pub struct RunArgs {
    /// The scenario script.
    scenario: PathBuf,
    /// Output directory for run.mcap and summary.json (default: `out/<scenario stem>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override a setting (dotted path, e.g. switch.b_th=0.7, snap.c_t=4,
    /// plant_inertia=drake_menagerie, operator.hand.stiffness=500) or a script variable read
    /// with variable("name", default). Repeatable. See scenarios/README.md.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_override)]
    set: Vec<Override>,
    /// Seed of the drill noise, the operator's tremor and the sensor noise (default 0).
    #[arg(long)]
    seed: Option<u64>,
    /// Do not record the MCAP (summary.json only).
    #[arg(long)]
    no_record: bool,
    /// Record every double with all its digits (default: f32 precision, a smaller file).
    #[arg(long)]
    full_precision: bool,
    /// Record every n-th control step (default 1: every step).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1000))]
    record_every: u64,
    /// Print the run's event log.
    #[arg(long)]
    events: bool,
    /// Do not draw DIR/plots/*.png.
    #[arg(long)]
    no_plots: bool,
    /// The figures' file format: png or svg.
    #[arg(long, value_name = "FORMAT", default_value = "png", value_parser = parse_format, conflicts_with = "no_plots")]
    plots: pathsnap_plot::Format,
    /// Stop the run (exit 2) when the simulated time reaches S seconds; 0: no limit.
    #[arg(long, value_name = "S", default_value_t = DEFAULT_MAX_SIM_TIME, value_parser = parse_limit)]
    max_sim_time: f64,
    /// Stop the run (exit 2) after S seconds of wall-clock time; 0: no limit [default: 600, with
    /// --live: none].
    #[arg(long, value_name = "S", value_parser = parse_limit)]
    max_wall_time: Option<f64>,
    /// Stop the run (exit 2) when run.mcap reaches MB megabytes (10^6 bytes); 0: no limit.
    #[arg(long, value_name = "MB", default_value_t = DEFAULT_MAX_RECORDING_MB, value_parser = parse_limit)]
    max_recording_mb: f64,
    /// Stream the run over the Foxglove WebSocket protocol while it simulates (open
    /// ws://HOST:PORT in Foxglove); the recording is written as well.
    #[arg(long, conflicts_with = "no_record")]
    live: bool,
    /// Port of the live view (0: any free port; the URL is printed on stderr).
    #[arg(long, default_value_t = 8765, requires = "live")]
    port: u16,
    /// Address the live view listens on (0.0.0.0: every interface).
    #[arg(long, default_value = "127.0.0.1", requires = "live")]
    host: String,
    /// Pace of the live view: this many times real time; 0: as fast as possible.
    #[arg(long, value_name = "X", default_value_t = 1.0, value_parser = parse_limit, requires = "live")]
    speed: f64,
    /// Start the run only once a live-view client has subscribed.
    #[arg(long, requires = "live")]
    wait_for_client: bool,
}

/// Default `--max-sim-time` in seconds: an hour of robot time (the thesis experiments take about a minute).
pub const DEFAULT_MAX_SIM_TIME: f64 = 3600.0;
/// Default `--max-wall-time` in seconds: ten minutes (the longest bundled scenario takes seconds).
pub const DEFAULT_MAX_WALL_TIME: f64 = 600.0;
/// Default `--max-recording-mb`: 2 GB (an hour at every step is about 2.6 GB; use
/// `--record-every`).
pub const DEFAULT_MAX_RECORDING_MB: f64 = 2000.0;

/// The exit codes of `pathsnap run` (its `--help`).
pub const RUN_EXIT_CODES: &str = "\
Exit codes:
  0    every expectation held
  1    an expectation failed (listed in summary.json and on stdout)
  2    invalid script, argument or parameter (file:line:column: reason), a failed run
       (simulation or I/O error, naming the file and what was lost), or a limit reached
       (--max-sim-time, --max-wall-time, --max-recording-mb)
  130  interrupted by Ctrl-C (SIGINT) or SIGTERM
In every case but an unreadable script or invalid --set, DIR/summary.json and DIR/run.mcap
are written and complete up to the last simulated step.";

fn parse_limit(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(x) if x.is_finite() && x >= 0.0 => Ok(x),
        _ => Err(format!("{s:?}: expected a number >= 0")),
    }
}

#[derive(Args, Debug)]
pub struct PlotArgs {
    /// A recording (run.mcap). A damaged or unfinished one is plotted from what is valid, with
    /// where and why it ends on stderr, and exit code 1.
    recording: PathBuf,
    /// Output directory (default: plots/ next to the recording).
    #[arg(long)]
    out: Option<PathBuf>,
    /// The figures' file format: png or svg.
    #[arg(long, default_value = "png", value_parser = parse_format)]
    format: pathsnap_plot::Format,
}

fn parse_format(s: &str) -> Result<pathsnap_plot::Format, pathsnap_plot::UnknownFormat> {
    s.parse()
}

/// `pathsnap plot RUN.mcap [--out DIR] [--format png|svg]`.
pub fn plot(args: &PlotArgs) -> anyhow::Result<ExitCode> {
    let out = args.out.clone().unwrap_or_else(|| {
        args.recording
            .parent()
            .map(|p| p.join("plots"))
            .unwrap_or_else(|| PathBuf::from("plots"))
    });
    match pathsnap_plot::plot_run_report(
        &args.recording,
        &out,
        &pathsnap_plot::PlotOptions::default().format(args.format),
    ) {
        Ok(report) => {
            for f in report.written() {
                outln!("{}", f.display());
            }
            for d in &report.decode_errors {
                errln!(
                    "warning: {}: {} messages on {} could not be decoded (left out): {}",
                    args.recording.display(),
                    d.count,
                    d.topic,
                    d.first
                );
            }
            match &report.truncated {
                Some(why) => {
                    errln!(
                        "error: {}: {why}; drew the {} figures from what is valid",
                        args.recording.display(),
                        report.figures.len()
                    );
                    Ok(ExitCode::from(1))
                }
                None => Ok(ExitCode::SUCCESS),
            }
        }
        Err(e) => {
            errln!("error: {e}");
            Ok(ExitCode::from(2))
        }
    }
}

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// The scenario script.
    scenario: PathBuf,
    /// Overrides to validate, as for `run`.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = parse_override)]
    set: Vec<Override>,
}

fn parse_override(s: &str) -> Result<Override, String> {
    Override::parse(s).map_err(|e| e.to_string())
}

/// The flag Ctrl-C (SIGINT) and SIGTERM set (the handler can be installed only once per
/// process): the run stops after the current step and writes its summary and recording.
fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        if let Err(e) = ctrlc::set_handler(move || f.store(true, Ordering::Relaxed)) {
            errln!("warning: cannot install the Ctrl-C/SIGTERM handler: {e}");
        }
        flag
    })
    .clone()
}

fn progress_bar() -> Option<pathsnap_scripting::ProgressFn> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let mut bar: Option<indicatif::ProgressBar> = None;
    Some(Box::new(move |p: &Progress| {
        if p.wall_time_s < 1.0 {
            return;
        }
        let b = bar.get_or_insert_with(|| {
            let b = indicatif::ProgressBar::new_spinner();
            b.set_style(
                indicatif::ProgressStyle::with_template("{spinner} {msg}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
            );
            b.enable_steady_tick(Duration::from_millis(120));
            b
        });
        b.set_message(format!(
            "simulated {:.1} s in {:.1} s ({}x real time)",
            p.sim_time_s,
            p.wall_time_s,
            real_time_factor(p.sim_time_s / p.wall_time_s)
        ));
    }))
}

/// A real-time factor for people: whole numbers from 10x, two digits below (a paced live run
/// at `--speed 0.25` is "0.25x", not "0x").
fn real_time_factor(x: f64) -> String {
    if x >= 10.0 {
        format!("{x:.0}")
    } else {
        format!("{x:.2}")
    }
}

fn default_out(scenario: &Path) -> PathBuf {
    let stem = scenario
        .file_stem()
        .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from("out").join(stem)
}

fn print_summary(r: &RunReport) {
    let s = &r.summary;
    outln!(
        "{}: {:.2} s simulated in {:.2} s ({}x real time), {} steps",
        s.scenario,
        s.sim_time_s,
        s.wall_time_s,
        real_time_factor(s.real_time_factor),
        s.steps
    );
    for p in &s.paths {
        if p.active_time_s > 0.0 {
            outln!(
                "  {:<12} active {:6.2} s (drilling {:5.2} s)  transversal error {:6.2} mm  rotation error {:.4}",
                p.name,
                p.active_time_s,
                p.drilling_time_s,
                p.max_transversal_error_m * 1e3,
                p.max_rotation_error
            );
        }
    }
    let ins = s.snaps.iter().filter(|x| x.event == "in").count();
    let outs = s.snaps.len() - ins;
    outln!(
        "  snaps in/out {ins}/{outs}, switches {}, holes drilled {}, taught paths {}",
        s.switches.len(),
        s.holes_drilled,
        s.taught_paths.len()
    );
    for t in &s.taught_paths {
        outln!(
            "  taught {:<10} {:5.2} mm, {:.3} deg from hole {}",
            t.name,
            t.position_error_m * 1e3,
            t.orientation_error_deg,
            t.reference_hole
        );
    }
    outln!(
        "  max torque step {:.3} Nm, max operator force {:.1} N",
        s.max_torque_step_nm,
        s.max_operator_force_n
    );
    outln!(
        "  expectations: {} passed, {} failed",
        s.expectations.passed,
        s.expectations.failed
    );
    for m in &s.expectations.messages {
        outln!("  FAILED {m}");
    }
    if let Some(p) = &r.mcap {
        let size = s.mcap_bytes.unwrap_or(0) as f64 / 1e6;
        match s.mcap_messages {
            Some(n) => outln!("  recording {} ({size:.1} MB, {n} messages)", p.display()),
            None => outln!("  recording {} ({size:.1} MB, incomplete: see the error)", p.display()),
        }
    }
    if let Some(p) = &r.summary_path {
        outln!("  summary {}", p.display());
    }
}

pub fn run(args: &RunArgs) -> anyhow::Result<ExitCode> {
    let scenario = match Scenario::load(&args.scenario) {
        Ok(s) => s,
        Err(e) => {
            errln!("error: {e}");
            return Ok(ExitCode::from(e.exit_code()));
        }
    };
    let out = args.out.clone().unwrap_or_else(|| default_out(&args.scenario));
    let interrupt = interrupt_flag();
    let live = if args.live {
        match LiveServer::start(&args.host, args.port) {
            Ok(server) => {
                errln!(
                    "live view: {} (Foxglove: Open connection, Foxglove WebSocket)",
                    server.url()
                );
                Some(server)
            }
            Err(e) => {
                errln!("error: {e}");
                return Ok(ExitCode::from(2));
            }
        }
    } else {
        None
    };
    let opts = RunOptions {
        out_dir: Some(out.clone()),
        record: !args.no_record,
        precision: if args.full_precision {
            Precision::Full
        } else {
            Precision::Compact
        },
        record_every: args.record_every,
        seed: args.seed,
        overrides: args.set.clone(),
        interrupt: Some(interrupt.clone()),
        progress: progress_bar(),
        step_hook: live.as_ref().filter(|_| args.speed > 0.0).map(|_| {
            let mut pacer = Pacer::new(args.speed, interrupt.clone());
            Box::new(move |cell: &pathsnap_sim::cell::Cell| {
                pacer.pace(cell.t());
                true
            }) as pathsnap_scripting::StepHook
        }),
        max_sim_time: Some(if args.max_sim_time > 0.0 {
            args.max_sim_time
        } else {
            f64::INFINITY
        }),
        max_wall_time: Some(
            args.max_wall_time
                .unwrap_or(if args.live { 0.0 } else { DEFAULT_MAX_WALL_TIME }),
        )
        .filter(|s| *s > 0.0),
        max_recording_bytes: (args.max_recording_mb > 0.0).then_some((args.max_recording_mb * 1e6) as u64),
        live: live.as_ref().map(|l| l.sink(args.wait_for_client, interrupt.clone())),
    };
    let report = scenario.run(opts);
    if let Some(server) = live {
        server.stop();
    }
    let report = match report {
        Ok(r) => r,
        Err(e) => {
            errln!("error: {e}");
            return Ok(ExitCode::from(e.exit_code()));
        }
    };
    // The figures, from the finished recording.
    let mut figures = Vec::new();
    if let (Some(mcap), false) = (&report.mcap, args.no_plots) {
        let options = pathsnap_plot::PlotOptions::default().format(args.plots);
        match pathsnap_plot::plot_run_with(mcap, &out.join("plots"), &options) {
            Ok(files) => figures = files,
            Err(e) => errln!("warning: no plots: {e}"),
        }
    }
    if args.events {
        for e in report.event_lines() {
            outln!("{e}");
        }
    }
    print_summary(&report);
    if !figures.is_empty() {
        outln!("  plots {} ({} figures)", out.join("plots").display(), figures.len());
    }
    if let Some(e) = &report.error {
        errln!("error: {e}");
    }
    if let Some(e) = &report.summary_error {
        // Nothing is lost: the summary goes to stdout instead.
        errln!("error: {e}; the summary follows on stdout");
        outln!("{}", serde_json::to_string_pretty(&report.summary).unwrap_or_default());
        return Ok(ExitCode::from(2));
    }
    Ok(ExitCode::from(report.exit_code()))
}

pub fn check(args: &CheckArgs) -> anyhow::Result<ExitCode> {
    let result = Scenario::load(&args.scenario).and_then(|s| s.check(&args.set).map(|()| s));
    match result {
        Ok(s) => {
            let vars = s.variables();
            outln!(
                "{}: ok{}",
                args.scenario.display(),
                if vars.is_empty() {
                    String::new()
                } else {
                    format!(" (variables: {})", vars.into_iter().collect::<Vec<_>>().join(", "))
                }
            );
            Ok(ExitCode::SUCCESS)
        }
        Err(e) => {
            errln!("error: {e}");
            Ok(ExitCode::from(e.exit_code()))
        }
    }
}
