//! `pathsnap urdf [--tool drill|none] [--inertia SET] [--out FILE]`: the URDF of the iiwa 14
//! generated from `pathsnap-models` (kinematics, limits, inertial parameters, visuals made of
//! primitives). Its link names are the frames of the recording's `/tf`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Args;
use pathsnap_models::{iiwa14, urdf::iiwa14_urdf, InertiaSet, ToolKind};

use crate::model_cmd::{parse_inertia, parse_tool};

#[derive(Args, Debug)]
pub struct UrdfArgs {
    /// Tool on the flange: drill (TCP at the drill tip) or none (TCP = flange).
    #[arg(long, default_value = "drill", value_parser = parse_tool)]
    tool: ToolKind,
    /// Inertia set of the links: lbrstack_cad (nominal) or drake_menagerie.
    #[arg(long, default_value = "lbrstack_cad", value_parser = parse_inertia)]
    inertia: InertiaSet,
    /// Write the URDF to this file instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

pub fn run(args: &UrdfArgs) -> anyhow::Result<ExitCode> {
    let model = iiwa14(args.inertia, args.tool).context("building the robot model")?;
    let text = iiwa14_urdf(&model);
    match &args.out {
        Some(path) => std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?,
        None => crate::out::stdout(format_args!("{text}")),
    }
    Ok(ExitCode::SUCCESS)
}
