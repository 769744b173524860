//! `pathsnap identify [--set NAME=VALUE]... [--poses N] [--out FILE]`: builds the cell of the
//! settings (the plant's inertia set, tool errors, start pose, noise, ...), runs the load-data
//! and gravity identification from its start pose and writes the identified model as JSON
//! (`IdentifiedModel`, with the full report under `report`).

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context};
use clap::Args;
use pathsnap_scripting::settings;
use pathsnap_scripting::Override;
use pathsnap_sim::{Cell, CellConfig, IdentifyOptions};

#[derive(Args, Debug)]
pub struct IdentifyArgs {
    /// A setting of the cell, as for `run` (e.g. plant_inertia=drake_menagerie,
    /// plant.tool_mass_error=0.25, q0=[...]). Repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE", value_parser = Override::parse)]
    set: Vec<Override>,
    /// Number of measurement poses (3 ..= 40).
    #[arg(long, default_value_t = 12)]
    poses: usize,
    /// Write the JSON to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: &IdentifyArgs) -> anyhow::Result<ExitCode> {
    let mut v = serde_json::to_value(CellConfig::default()).context("the default cell configuration")?;
    for o in &args.set {
        let Some(path) = o.config_path() else {
            bail!(
                "--set {}: not a setting of the cell (identify has no script, so no script variables)",
                o.name
            );
        };
        settings::set(&mut v, &path, o.value.clone()).map_err(|e| anyhow::anyhow!("--set {}: {e}", o.name))?;
    }
    let config: CellConfig =
        serde_json::from_value(v).map_err(|e| anyhow::anyhow!("--set: {}", settings::serde_message(&e)))?;
    let mut cell = Cell::new(config).map_err(|e| anyhow::anyhow!("building the cell: {e}"))?;
    let opts = IdentifyOptions {
        poses: args.poses,
        ..IdentifyOptions::default()
    };
    let report = cell
        .identify_load(&opts)
        .map_err(|e| anyhow::anyhow!("identification: {e}"))?;
    let mut doc = serde_json::to_value(report.model()).context("the identified model")?;
    doc["report"] = serde_json::to_value(&report).context("the report")?;
    let text = serde_json::to_string_pretty(&doc).context("JSON")?;
    match &args.out {
        Some(path) => std::fs::write(path, text + "\n").with_context(|| format!("writing {}", path.display()))?,
        None => crate::out::stdout(format_args!("{text}\n")),
    }
    Ok(ExitCode::SUCCESS)
}
