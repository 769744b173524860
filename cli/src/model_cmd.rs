//! `pathsnap model`: the model at one state, as a table or JSON (the stable interface for
//! checks from outside the Rust API).

use std::process::ExitCode;

use crate::out::outln;
use clap::Args;
use nalgebra::SVector;
use pathsnap_models::{iiwa14_report, InertiaSet, ModelReport, ToolKind, IIWA_DOF};

type Joints = SVector<f64, IIWA_DOF>;

#[derive(Args, Debug)]
pub struct ModelArgs {
    /// Joint positions (rad), 7 comma-separated numbers (`--q=-0.1,0.2,...` or `--q -0.1,0.2,...`).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_joints, value_name = "Q1,..,Q7")]
    q: Joints,
    /// Joint velocities [rad/s] (default zero).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_joints, value_name = "DQ1,..,DQ7")]
    dq: Option<Joints>,
    /// Joint accelerations [rad/s^2] for the inverse dynamics (default zero).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_joints, value_name = "DDQ1,..,DDQ7")]
    ddq: Option<Joints>,
    /// Inertia set: lbrstack_cad (nominal) or drake_menagerie.
    #[arg(long, default_value = "lbrstack_cad", value_parser = parse_inertia)]
    inertia: InertiaSet,
    /// Tool on the flange: drill (TCP at the drill tip) or none (TCP = flange).
    #[arg(long, default_value = "drill", value_parser = parse_tool)]
    tool: ToolKind,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

fn parse_joints(s: &str) -> Result<Joints, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != IIWA_DOF {
        return Err(format!(
            "expected {IIWA_DOF} comma-separated numbers, got {} in {s:?}",
            parts.len()
        ));
    }
    let mut v = Joints::zeros();
    for (i, p) in parts.iter().enumerate() {
        let x: f64 = p
            .parse()
            .map_err(|_| format!("entry {} ({p:?}) is not a number", i + 1))?;
        if !x.is_finite() {
            return Err(format!("entry {} ({p:?}) is not finite", i + 1));
        }
        v[i] = x;
    }
    Ok(v)
}

pub(crate) fn parse_inertia(s: &str) -> Result<InertiaSet, String> {
    s.parse().map_err(|e: pathsnap_models::ModelError| e.to_string())
}

pub(crate) fn parse_tool(s: &str) -> Result<ToolKind, String> {
    s.parse().map_err(|e: pathsnap_models::ModelError| e.to_string())
}

pub fn run(args: &ModelArgs) -> anyhow::Result<ExitCode> {
    let report = iiwa14_report(
        args.inertia,
        args.tool,
        &args.q,
        &args.dq.unwrap_or_else(Joints::zeros),
        &args.ddq.unwrap_or_else(Joints::zeros),
    )?;
    if args.json {
        outln!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(&report);
    }
    Ok(ExitCode::SUCCESS)
}

fn fmt_vec(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:>11.6}")).collect::<Vec<_>>().join(" ")
}

fn print_table(r: &ModelReport) {
    outln!("{} (inertia {}, tool {})", r.robot, r.inertia_set, r.tool);
    outln!("q        [rad]    {}", fmt_vec(&r.q));
    outln!("dq       [rad/s]  {}", fmt_vec(&r.dq));
    outln!("ddq      [rad/s2] {}", fmt_vec(&r.ddq));
    outln!("tcp_pos  [m]      {}", fmt_vec(&r.tcp_pos));
    outln!("tcp_quat (w,x,y,z){}", fmt_vec(&r.tcp_quat));
    outln!("flange   [m]      {}", fmt_vec(&r.flange_pos));
    outln!("jacobian (rows: vx vy vz wx wy wz)");
    for row in &r.jacobian {
        outln!("                  {}", fmt_vec(row));
    }
    outln!("jdot_qdot         {}", fmt_vec(&r.jdot_qdot));
    outln!("mass_matrix [kg m^2]");
    for row in &r.mass_matrix {
        outln!("                  {}", fmt_vec(row));
    }
    outln!("coriolis_matrix (Mdot = C + C^T)");
    for row in &r.coriolis_matrix {
        outln!("                  {}", fmt_vec(row));
    }
    outln!("gravity  [Nm]     {}", fmt_vec(&r.gravity));
    outln!("tau_rnea [Nm]     {}", fmt_vec(&r.tau_rnea));
    outln!(
        "energy   [J]      kinetic {:.6}, potential {:.6}",
        r.kinetic_energy,
        r.potential_energy
    );
    outln!("mass     [kg]     {:.6}", r.total_mass);
}
