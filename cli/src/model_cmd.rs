//! `pathsnap model`: the model at one state, as a table or JSON (the stable interface for
//! checks from outside the Rust API).

use std::process::ExitCode;

use clap::Args;
use nalgebra::{SMatrix, SVector};
use pathsnap_models::{
    compute_all_terms, iiwa14, kinetic_energy, potential_energy, rnea, spatial::quat_wxyz, Data, InertiaSet, ToolKind,
    IIWA_DOF,
};
use serde::Serialize;

type Joints = SVector<f64, IIWA_DOF>;

#[derive(Args, Debug)]
pub struct ModelArgs {
    /// Joint positions [rad], 7 comma-separated numbers (`--q=-0.1,0.2,...` or `--q -0.1,0.2,...`).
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

/// The JSON document. Field names are a stable interface (design.md); extend, never rename.
#[derive(Serialize)]
struct ModelReport {
    robot: String,
    inertia_set: &'static str,
    tool: &'static str,
    q: Vec<f64>,
    dq: Vec<f64>,
    ddq: Vec<f64>,
    /// TCP position in the base frame [m].
    tcp_pos: [f64; 3],
    /// TCP orientation (w, x, y, z), w >= 0.
    tcp_quat: [f64; 4],
    /// TCP rotation matrix, rows.
    tcp_rot: Vec<Vec<f64>>,
    flange_pos: [f64; 3],
    flange_quat: [f64; 4],
    /// 6x7, rows [linear; angular] in the base frame, at the TCP.
    jacobian: Vec<Vec<f64>>,
    /// TCP twist J dq, [linear; angular].
    tcp_twist: Vec<f64>,
    /// Jdot(q, dq) dq at the TCP, [linear; angular].
    jdot_qdot: Vec<f64>,
    mass_matrix: Vec<Vec<f64>>,
    /// C(q, dq) with Mdot = C + C^T.
    coriolis_matrix: Vec<Vec<f64>>,
    gravity: Vec<f64>,
    /// RNEA(q, dq, ddq) = M ddq + C dq + g.
    tau_rnea: Vec<f64>,
    kinetic_energy: f64,
    potential_energy: f64,
    total_mass: f64,
}

fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R).map(|r| (0..C).map(|c| m[(r, c)]).collect()).collect()
}

pub fn run(args: &ModelArgs) -> anyhow::Result<ExitCode> {
    let model = iiwa14(args.inertia, args.tool)?;
    let mut d = Data::new(&model);
    let q = args.q;
    let dq = args.dq.unwrap_or_else(Joints::zeros);
    let ddq = args.ddq.unwrap_or_else(Joints::zeros);
    let tau = *rnea(&model, &mut d, &q, &dq, &ddq);
    let ke = kinetic_energy(&model, &mut d, &q, &dq);
    let pe = potential_energy(&model, &mut d, &q);
    compute_all_terms(&model, &mut d, &q, &dq);
    let report = ModelReport {
        robot: model.name().to_string(),
        inertia_set: args.inertia.name(),
        tool: args.tool.name(),
        q: q.as_slice().to_vec(),
        dq: dq.as_slice().to_vec(),
        ddq: ddq.as_slice().to_vec(),
        tcp_pos: d.tcp_pos.into(),
        tcp_quat: d.tcp_quat_wxyz(),
        tcp_rot: rows(&d.tcp_rot),
        flange_pos: d.flange_pos.into(),
        flange_quat: quat_wxyz(&d.flange_rot),
        jacobian: rows(&d.jacobian),
        tcp_twist: d.tcp_twist.as_slice().to_vec(),
        jdot_qdot: d.jdot_qdot.as_slice().to_vec(),
        mass_matrix: rows(&d.mass_matrix),
        coriolis_matrix: rows(&d.coriolis),
        gravity: d.gravity.as_slice().to_vec(),
        tau_rnea: tau.as_slice().to_vec(),
        kinetic_energy: ke,
        potential_energy: pe,
        total_mass: model.total_mass(),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print_table(&report);
    }
    Ok(ExitCode::SUCCESS)
}

fn fmt_vec(v: &[f64]) -> String {
    v.iter().map(|x| format!("{x:>11.6}")).collect::<Vec<_>>().join(" ")
}

fn print_table(r: &ModelReport) {
    println!("{} (inertia {}, tool {})", r.robot, r.inertia_set, r.tool);
    println!("q        [rad]    {}", fmt_vec(&r.q));
    println!("dq       [rad/s]  {}", fmt_vec(&r.dq));
    println!("ddq      [rad/s2] {}", fmt_vec(&r.ddq));
    println!("tcp_pos  [m]      {}", fmt_vec(&r.tcp_pos));
    println!("tcp_quat (w,x,y,z){}", fmt_vec(&r.tcp_quat));
    println!("flange   [m]      {}", fmt_vec(&r.flange_pos));
    println!("jacobian (rows: vx vy vz wx wy wz)");
    for row in &r.jacobian {
        println!("                  {}", fmt_vec(row));
    }
    println!("jdot_qdot         {}", fmt_vec(&r.jdot_qdot));
    println!("mass_matrix [kg m^2]");
    for row in &r.mass_matrix {
        println!("                  {}", fmt_vec(row));
    }
    println!("coriolis_matrix (Mdot = C + C^T)");
    for row in &r.coriolis_matrix {
        println!("                  {}", fmt_vec(row));
    }
    println!("gravity  [Nm]     {}", fmt_vec(&r.gravity));
    println!("tau_rnea [Nm]     {}", fmt_vec(&r.tau_rnea));
    println!(
        "energy   [J]      kinetic {:.6}, potential {:.6}",
        r.kinetic_energy, r.potential_energy
    );
    println!("mass     [kg]     {:.6}", r.total_mass);
}
