//! The drill/plywood force model: the wrench a plywood panel exerts on the bit of the cordless
//! drill (MAKITA DHP446, thesis Table A.2) that the robot carries, through the four phases of a
//! hand-guided drilling process (thesis Section 5.2, Figure 5.7): *approach* (free), *drilling*
//! (the bit advances slowly against the thrust, with force fluctuations), *breakthrough* (the
//! thrust collapses and the operator's push accelerates the drill) and *retract* (the bit is
//! pulled back through the hole against a small drag).
//!
//! # Geometry
//!
//! The TCP is the drill tip and its z axis `a` is the drill axis, pointing into the panel
//! (`docs/cell.md`). A [`Panel`] is an oriented box: the center of its front surface, the
//! outward normal `n` of that surface (the side the drill comes from), an in-plane axis `u`
//! (`v = n x u`), width, height and thickness `T`. A point is inside the panel's slab when its
//! depth below the front surface `s = (c - p) . n` is in `(0, T)` and it lies within the outline.
//! The bit is assumed to come from the front side: the slab pushes a tip inside it back out
//! through the front surface; a tip behind the panel (`s >= T`) feels nothing.
//!
//! A hole is a state: its entry point `p_e` on the front surface, its axis `d` (the drill axis
//! when it was started), its cut depth `l` along `d` and its through length `L = T / cos(theta)`
//! (`cos(theta) = d . (-n)`). The tip's axial coordinate in the hole is `x = (p - p_e) . d`.
//!
//! # Contact and cutting: a series elasto-plastic element
//!
//! Solid wood ahead of the bit (the front surface before a hole exists, the bottom of a hole
//! after) is a penalty spring-damper on the penetration `e = x - l`:
//! `F_c = max(0, k_c e + d_c (x_dot - l_dot))` along `-d` (no adhesion; the damper acts on the
//! compression rate, so steady cutting is not damped twice). The bit cannot pass through wood
//! without cutting: the cut depth `l` advances only while the spindle runs, at the rate at which
//! the contact force exceeds the cutting resistance of the thrust law
//!
//! `F = w(l) (F_0 + k_f D f_r)`, `f_r = l_dot / n_s` [mm/rev],
//!
//! (wood drilling thrust is roughly linear in feed per revolution; `k_f` is the thrust
//! coefficient per unit diameter, `F_0` the zero-feed intercept from chisel-edge indentation
//! and margin friction, `n_s` the spindle speed in rev/s, `w` the breakthrough factor). In SI
//! the law is a threshold damper: `F = w (F_0 + c_f l_dot)` with `c_f = k_f D / n_s`. The cut
//! depth is updated *implicitly* (backward Euler on `l`), which gives the closed form
//!
//! `l_dot = max(0, F_trial - w F_0) / (w c_f + k_c dt + d_c)`, `F_trial = k_c (x - l) + d_c x_dot`,
//!
//! stable for any `w`, including `w -> 0` at breakthrough. `l` never exceeds the tip position
//! (the bit cannot cut ahead of itself) nor `L`. At steady cutting `F_c = w (F_0 + c_f x_dot)`
//! exactly: the operator's push sets the feed. Below `F_0` the spinning bit only rubs on the
//! bottom. With the spindle stopped the bottom is a plain stiff contact.
//!
//! # Torque, fluctuations, lateral force
//!
//! * Cutting torque about the drill axis (the reaction the operator feels), from the energy
//!   balance `M omega = u (pi D^2 / 4) x_dot`: `M = M_0 min(F_c / F_0, w) + w u D^2 f_r / 8`,
//!   with `u` the effective specific cutting energy. It acts on the bit as `-M a` (opposing the
//!   right-handed spindle rotation about `+a`).
//! * Thrust and torque ripple while the spinning bit bears on wood: the factor
//!   `1 + r_1 sin(phi) + r_2 sin(2 phi) + sigma N(0, 1)` (clamped at zero) on `F_c` and `M`,
//!   `phi` the spindle angle (integrated at the spindle speed while it runs). The fundamental
//!   comes from run-out (one lip cutting more than the other), the harmonic from the two lips.
//! * A lateral force `rho_lat F_c` rotating with the spindle, perpendicular to `a` (run-out and
//!   grain), base frame.
//!
//! # Hole wall, breakthrough, retract
//!
//! Inside a hole the bit shank is held by the wall over the engaged length
//! `lambda = clamp(min(x, hole end), 0)`: a Winkler foundation (stiffness and damping per unit
//! length) on the radial offset of the bit axis from the hole axis, integrated exactly (for a
//! linear offset distribution) with two Gauss points, each applying its force at its point on
//! the bit, so a tilted bit also feels the restoring moment. While the bit does not bear on the
//! bottom, a friction drag `mu_h lambda tanh(x_dot / 1 mm/s)` opposes axial motion (with the
//! bit bearing, that friction is part of the measured `F_0`).
//!
//! The breakthrough factor `w` is 1 until the cut (measured normal to the surface) reaches
//! `T - delta` and then drops smoothly (cubic smoothstep) to 0 at `T`: the exit plies split off
//! ahead of the bit over the last `delta` (1-2 mm for brad-point and twist bits). Then the hole
//! is through; only the wall and the drag remain, and a push that was balanced by the thrust
//! accelerates the drill (the steep rise of the path parameter in Figure 5.7).
//!
//! # Simplifications
//!
//! The front surface is frictionless (the bit can be slid across it before it bites); the
//! bit's shank is long enough to stay in the hole however far the tip goes past the back (the
//! chuck meeting the panel is not modelled); a hole keeps the axis it was started with (a bit
//! forced sideways is held by the wall, it does not ream); the spindle speed does not droop
//! under load and starts and stops instantly; the panels are rigid and fixed.
//!
//! # Numerics
//!
//! The step function allocates nothing and is deterministic for a seed. Inputs must be finite
//! (else an error); positions are clamped to +-1e6 m, velocities to +-1e4 m/s or rad/s and the
//! time step to at most 1 s, and the wrench is magnitude-limited, so every output is finite.
//! The contact is meant to be evaluated once per plant step and held (zero-order hold); see
//! [`PlywoodParams`] for the stability reasoning.

use std::f64::consts::{FRAC_1_SQRT_2, TAU};

use nalgebra::{Matrix3, Vector3, Vector6};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use crate::error::{check_finite, PlantError};

/// Holes a panel can hold (a fixed array: the step function must not allocate). A panel whose
/// holes are used up only offers its surface contact.
pub const MAX_HOLES_PER_PANEL: usize = 4;

/// Smallest cosine between the drill axis and the inward panel normal at which the spinning
/// bit bites and starts a hole (60 deg); at flatter angles it skids on the surface.
pub const MIN_ENTRY_COS: f64 = 0.5;

/// Axial speed below which a bit in a hole is not considered retracting [m/s] (1 mm/s, well
/// below the 2-8 mm/s drilling feeds), also the regularisation speed of the hole drag.
pub const SPEED_EPS: f64 = 1e-3;

const POSITION_LIMIT: f64 = 1e6;
const VELOCITY_LIMIT: f64 = 1e4;
const MAX_DT: f64 = 1.0;

/// Material of a plywood panel and its interaction with the bit.
///
/// Defaults are for birch/poplar plywood drilled with a sharp 6-10 mm wood twist or brad-point
/// bit at about 1400 rpm, chosen so the thrust law gives the 20-60 N of hand-fed drilling at
/// 2-8 mm/s (0.09-0.34 mm/rev): with `D` = 8 mm, `F` = 26 N at 2 mm/s and 59 N at 8 mm/s.
/// That is the range in which the thesis's operator pushed (errors of 3.8-5 mm against
/// transversal stiffnesses of a few hundred N/m to kN/m, Section 5.2-5.3) and matches the
/// order of published thrusts for wood-based panels at low feeds.
///
/// Stability (the contact is evaluated once per 1 ms step and held): a spring `k` on an
/// apparent mass `m` under explicit force evaluation is stable for `omega dt = sqrt(k/m) dt < 2`;
/// the default 3e4 N/m gives `omega dt` = 0.08 at the iiwa's ~5 kg apparent TCP mass and 0.17
/// even at 1 kg. The hold delays the force by half a step, which removes about `k dt / 2` =
/// 15 Ns/m of damping; the default 300 Ns/m damper exceeds that twentyfold (damping ratio 0.39
/// at 5 kg, 0.87 at 1 kg) and stays far below the explicit limit `d dt / m < 2` (0.06 at 5 kg).
/// The wall foundation (2e6 N/m per m of engaged length) gives 3.6e4 N/m over an 18 mm panel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlywoodParams {
    /// Thrust coefficient `k_f` [N/mm^2] = N per mm of bit diameter per mm/rev of feed.
    /// Default 16: `k_f D` = 128 N/(mm/rev) for an 8 mm bit. Allowed 0.1 ..= 1000.
    pub thrust_coefficient: f64,
    /// Zero-feed thrust intercept `F_0` \[N\]: chisel-edge/spur indentation and margin friction,
    /// also the push below which a spinning bit does not cut. Default 15 N. Allowed 0.1 ..= 500.
    pub thrust_offset: f64,
    /// Effective specific cutting energy `u` [J/cm^3 = N/mm^2] for the feed-dependent torque
    /// `u D^2 f_r / 8`. Default 150: orthogonal cutting of wood at 0.05-0.15 mm chip thickness
    /// needs 10-20 N per mm of edge, i.e. 100-200 N/mm^2 with the size effect of thin chips;
    /// 0.24 Nm at 8 mm and 0.2 mm/rev. Allowed 0 ..= 5000.
    pub specific_cutting_energy: f64,
    /// Torque at the onset of cutting `M_0` \[Nm\] (spur, margin and chip-transport friction);
    /// scaled with the contact force below `F_0`. Default 0.3 Nm, so a hand-fed 8 mm bit needs
    /// 0.5-0.7 Nm (the low end of the 0.5-3 Nm a cordless drill delivers in wood; DHP446
    /// maximum 42 Nm). Allowed 0 ..= 20.
    pub torque_offset: f64,
    /// Depth `delta` \[m\] (normal to the surface) over which the thrust drops to zero before the
    /// cut reaches the back surface: the exit plies split off ahead of the bit. Default 1.5 mm
    /// (brad-point spur length; a 118 deg twist point of 8 mm is 2.4 mm long). Allowed
    /// 0.1 mm ..= 10 mm and at most the panel thickness.
    pub breakthrough_zone: f64,
    /// Penalty stiffness `k_c` of solid wood ahead of the bit [N/m]. Default 3e4 N/m: 1 mm under
    /// a 30 N push (stiff for a hand-guided drill, soft enough for a 1 ms explicit step, see
    /// above). Allowed 100 ..= 1e7.
    pub contact_stiffness: f64,
    /// Penalty damping `d_c` [Ns/m] on the compression rate. Default 300 Ns/m (see above).
    /// Allowed 0 ..= 1e5.
    pub contact_damping: f64,
    /// Radial stiffness of the hole wall per unit engaged length [N/m^2]. Default 2e6 (3.6e4 N/m
    /// over 18 mm, the same order as `k_c`). Allowed 0 ..= 1e9.
    pub wall_stiffness: f64,
    /// Radial damping of the hole wall per unit engaged length [Ns/m^2]. Default 2e4 (360 Ns/m
    /// over 18 mm). Allowed 0 ..= 1e7.
    pub wall_damping: f64,
    /// Axial friction drag of the hole on the bit per unit engaged length [N/m] while the bit
    /// does not bear on the bottom (after breakthrough, retracting). Default 100 N/m: 1.8 N over
    /// an 18 mm panel (a bit slides out of its own hole almost freely). Allowed 0 ..= 1e4.
    pub hole_friction: f64,
}

impl Default for PlywoodParams {
    fn default() -> Self {
        Self {
            thrust_coefficient: 16.0,
            thrust_offset: 15.0,
            specific_cutting_energy: 150.0,
            torque_offset: 0.3,
            breakthrough_zone: 1.5e-3,
            contact_stiffness: 3e4,
            contact_damping: 300.0,
            wall_stiffness: 2e6,
            wall_damping: 2e4,
            hole_friction: 100.0,
        }
    }
}

impl PlywoodParams {
    /// Checks every value against its allowed range (field names `material.*`).
    pub fn validate(&self) -> Result<(), PlantError> {
        self.validate_named("material")
    }

    fn validate_named(&self, prefix: &str) -> Result<(), PlantError> {
        check_range(
            prefix,
            "thrust_coefficient",
            self.thrust_coefficient,
            0.1,
            1000.0,
            " N/mm^2",
        )?;
        check_range(prefix, "thrust_offset", self.thrust_offset, 0.1, 500.0, " N")?;
        check_range(
            prefix,
            "specific_cutting_energy",
            self.specific_cutting_energy,
            0.0,
            5000.0,
            " N/mm^2",
        )?;
        check_range(prefix, "torque_offset", self.torque_offset, 0.0, 20.0, " Nm")?;
        check_range(prefix, "breakthrough_zone", self.breakthrough_zone, 1e-4, 1e-2, " m")?;
        check_range(prefix, "contact_stiffness", self.contact_stiffness, 100.0, 1e7, " N/m")?;
        check_range(prefix, "contact_damping", self.contact_damping, 0.0, 1e5, " Ns/m")?;
        check_range(prefix, "wall_stiffness", self.wall_stiffness, 0.0, 1e9, " N/m^2")?;
        check_range(prefix, "wall_damping", self.wall_damping, 0.0, 1e7, " Ns/m^2")?;
        check_range(prefix, "hole_friction", self.hole_friction, 0.0, 1e4, " N/m")
    }
}

/// A plywood panel: an oriented box with its material.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Panel {
    /// Center of the front surface (the side the drill comes from), base frame \[m\].
    pub center: Vector3<f64>,
    /// Outward unit normal of the front surface (pointing toward the drill).
    pub normal: Vector3<f64>,
    /// In-plane unit axis along `width`, perpendicular to `normal`; the other in-plane axis is
    /// `normal x u_axis` (along `height`).
    pub u_axis: Vector3<f64>,
    /// Extent along `u_axis` \[m\], 0.01 ..= 5 m.
    pub width: f64,
    /// Extent along `normal x u_axis` \[m\], 0.01 ..= 5 m.
    pub height: f64,
    /// \[m\], 1 mm ..= 100 mm (plywood sheets are 3-40 mm; the drilling cell uses 15-18 mm).
    pub thickness: f64,
    /// The plywood's parameters (default: [`PlywoodParams::default`]).
    #[serde(default)]
    pub material: PlywoodParams,
}

impl Panel {
    /// A validated panel; `normal` is normalised and `u_axis` orthonormalised against it.
    pub fn new(
        center: Vector3<f64>,
        normal: Vector3<f64>,
        u_axis: Vector3<f64>,
        size: [f64; 2],
        thickness: f64,
        material: PlywoodParams,
    ) -> Result<Self, PlantError> {
        check_finite("panel.normal", normal.as_slice())?;
        check_finite("panel.u_axis", u_axis.as_slice())?;
        let nn = normal.norm();
        if nn < 1e-9 {
            return Err(PlantError::invalid(
                "panel.normal",
                format!("{normal:?}"),
                "a non-zero vector",
            ));
        }
        let n = normal / nn;
        let u = u_axis - u_axis.dot(&n) * n;
        let un = u.norm();
        if un < 1e-6 * u_axis.norm().max(1e-300) || un < 1e-9 {
            return Err(PlantError::invalid(
                "panel.u_axis",
                format!("{u_axis:?}"),
                "a vector not parallel to the normal",
            ));
        }
        let panel = Self {
            center,
            normal: n,
            u_axis: u / un,
            width: size[0],
            height: size[1],
            thickness,
            material,
        };
        panel.validate()?;
        Ok(panel)
    }

    /// A panel whose front surface is centred on `hole_pos` with normal `-drill_axis` (so the
    /// drill meets it head-on), `size = [width, height]` \[m\] and default material. The in-plane
    /// axis is the base axis least aligned with the normal, projected into the plane.
    pub fn from_hole(
        hole_pos: Vector3<f64>,
        drill_axis: Vector3<f64>,
        thickness: f64,
        size: [f64; 2],
    ) -> Result<Self, PlantError> {
        check_finite("panel.drill_axis", drill_axis.as_slice())?;
        let n = -drill_axis;
        let k = (0..3).fold(0, |best, i| if n[i].abs() < n[best].abs() { i } else { best });
        Self::new(
            hole_pos,
            n,
            Vector3::ith(k, 1.0),
            size,
            thickness,
            PlywoodParams::default(),
        )
    }

    /// The same panel with another material.
    pub fn with_material(mut self, material: PlywoodParams) -> Self {
        self.material = material;
        self
    }

    /// The second in-plane axis `normal x u_axis`.
    pub fn v_axis(&self) -> Vector3<f64> {
        self.normal.cross(&self.u_axis)
    }

    /// `(a, b, s)`: in-plane coordinates of `p` along `u_axis` and `v_axis` and its depth below
    /// the front surface \[m\].
    pub fn local(&self, p: &Vector3<f64>) -> (f64, f64, f64) {
        let r = p - self.center;
        (r.dot(&self.u_axis), r.dot(&self.v_axis()), -r.dot(&self.normal))
    }

    /// `p` is inside the panel's slab (strictly below the front surface, above the back).
    pub fn contains(&self, p: &Vector3<f64>) -> bool {
        let (a, b, s) = self.local(p);
        s > 0.0 && s < self.thickness && a.abs() <= 0.5 * self.width && b.abs() <= 0.5 * self.height
    }

    /// Checks geometry and material (field names `panel.*`).
    pub fn validate(&self) -> Result<(), PlantError> {
        self.validate_named("panel")
    }

    fn validate_named(&self, prefix: &str) -> Result<(), PlantError> {
        let vec_ok = |name: &str, v: &Vector3<f64>| -> Result<(), PlantError> {
            if v.iter().all(|x| x.is_finite()) {
                Ok(())
            } else {
                check_finite(&format!("{prefix}.{name}"), v.as_slice())
            }
        };
        vec_ok("center", &self.center)?;
        vec_ok("normal", &self.normal)?;
        vec_ok("u_axis", &self.u_axis)?;
        if self.center.norm() > 100.0 {
            return Err(PlantError::invalid(
                format!("{prefix}.center"),
                format!("{:?} m", self.center),
                "within 100 m of the base",
            ));
        }
        if (self.normal.norm() - 1.0).abs() > 1e-6 {
            return Err(PlantError::invalid(
                format!("{prefix}.normal"),
                format!("{:?}", self.normal),
                "a unit vector",
            ));
        }
        if (self.u_axis.norm() - 1.0).abs() > 1e-6 || self.u_axis.dot(&self.normal).abs() > 1e-6 {
            return Err(PlantError::invalid(
                format!("{prefix}.u_axis"),
                format!("{:?}", self.u_axis),
                "a unit vector perpendicular to the normal",
            ));
        }
        check_range(prefix, "width", self.width, 0.01, 5.0, " m")?;
        check_range(prefix, "height", self.height, 0.01, 5.0, " m")?;
        check_range(prefix, "thickness", self.thickness, 1e-3, 0.1, " m")?;
        self.material.validate_named(&format!("{prefix}.material"))?;
        if self.material.breakthrough_zone > self.thickness {
            return Err(PlantError::invalid(
                format!("{prefix}.material.breakthrough_zone"),
                format!("{} m", self.material.breakthrough_zone),
                format!("<= the panel thickness {} m", self.thickness),
            ));
        }
        Ok(())
    }
}

/// The centres of the reference cell's panels' front surfaces, base frame \[m\]: panel 1
/// horizontal, 2 tilted 45 deg, 3 vertical. Each panel's reference hole is at its centre.
pub const REFERENCE_PANEL_CENTERS: [[f64; 3]; 3] = [[0.55, -0.30, 0.20], [0.70, 0.05, 0.60], [0.70, 0.35, 0.45]];

/// The three panels of the reference drilling cell (`docs/cell.md`): 18 mm plywood,
/// 0.25 m x 0.25 m, front surfaces centred on the holes, normals against the drill axes
/// (0, 0, -1), (0.707, 0, -0.707) and (0, 1, 0). The panels do not intersect each other or
/// the other panels' drilling strokes.
pub fn reference_cell_panels() -> Vec<Panel> {
    let s = FRAC_1_SQRT_2;
    let panel = |center: [f64; 3], normal: [f64; 3], u: [f64; 3]| Panel {
        center: Vector3::from(center),
        normal: Vector3::from(normal),
        u_axis: Vector3::from(u),
        width: 0.25,
        height: 0.25,
        thickness: 0.018,
        material: PlywoodParams::default(),
    };
    let c = REFERENCE_PANEL_CENTERS;
    vec![
        panel(c[0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]),
        panel(c[1], [-s, 0.0, s], [s, 0.0, s]),
        panel(c[2], [0.0, -1.0, 0.0], [1.0, 0.0, 0.0]),
    ]
}

/// The bit and the drill: geometry, spindle, fluctuations and output limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrillParams {
    /// Bit diameter `D` \[m\]. Default 8 mm (the middle of the 6-10 mm wood bits a DHP446 drives
    /// in plywood; also the hole radius for re-entering a hole). Allowed 2 mm ..= 30 mm.
    pub bit_diameter: f64,
    /// Spindle speed while running \[rpm\]. Default 1400 rpm: DHP446 gear 2 is 0-1500 rpm at no
    /// load (gear 1 0-400 rpm); a loaded cordless drill runs a little below. Allowed 60 ..= 3000.
    pub spindle_speed_rpm: f64,
    /// Relative thrust/torque ripple at the spindle frequency (run-out: the two lips cut
    /// unequal chips). Default 0.15. Allowed 0 ..= 0.5.
    pub ripple_1x: f64,
    /// Relative ripple at twice the spindle frequency (the two lips). Default 0.05.
    /// Allowed 0 ..= 0.5.
    pub ripple_2x: f64,
    /// Standard deviation of the white relative noise on thrust and torque, drawn once per
    /// step (grain, knots, glue lines). Default 0.03. Allowed 0 ..= 0.3.
    pub noise_std: f64,
    /// Amplitude of the lateral force rotating with the spindle, relative to the contact force
    /// (run-out and grain). Default 0.08: 2-5 N at 25-60 N thrust. Allowed 0 ..= 0.5.
    pub lateral_ratio: f64,
    /// Seed of the noise generator (ChaCha8).
    pub seed: u64,
    /// Limit on the magnitude of the force \[N\], a numerical safeguard well above any
    /// hand-guided load. Default 2000 N. Allowed 10 ..= 1e5.
    pub max_force: f64,
    /// Limit on the magnitude of the torque \[Nm\]. Default 50 Nm (above the DHP446's 42 Nm
    /// hard-joint torque). Allowed 1 ..= 1000.
    pub max_torque: f64,
}

impl Default for DrillParams {
    fn default() -> Self {
        Self {
            bit_diameter: 8e-3,
            spindle_speed_rpm: 1400.0,
            ripple_1x: 0.15,
            ripple_2x: 0.05,
            noise_std: 0.03,
            lateral_ratio: 0.08,
            seed: 0,
            max_force: 2000.0,
            max_torque: 50.0,
        }
    }
}

impl DrillParams {
    /// Checks every value against its allowed range (field names `drill.*`).
    pub fn validate(&self) -> Result<(), PlantError> {
        let p = "drill";
        check_range(p, "bit_diameter", self.bit_diameter, 2e-3, 30e-3, " m")?;
        check_range(p, "spindle_speed_rpm", self.spindle_speed_rpm, 60.0, 3000.0, " rpm")?;
        check_range(p, "ripple_1x", self.ripple_1x, 0.0, 0.5, "")?;
        check_range(p, "ripple_2x", self.ripple_2x, 0.0, 0.5, "")?;
        check_range(p, "noise_std", self.noise_std, 0.0, 0.3, "")?;
        check_range(p, "lateral_ratio", self.lateral_ratio, 0.0, 0.5, "")?;
        check_range(p, "max_force", self.max_force, 10.0, 1e5, " N")?;
        check_range(p, "max_torque", self.max_torque, 1.0, 1000.0, " Nm")
    }

    /// Spindle frequency \[Hz\].
    pub fn spindle_frequency(&self) -> f64 {
        self.spindle_speed_rpm / 60.0
    }
}

/// The drill and the panels it may meet. The default is the reference cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DrillConfig {
    /// The bit and the drill.
    pub drill: DrillParams,
    /// The panels the bit may meet, in the base frame.
    pub panels: Vec<Panel>,
}

impl Default for DrillConfig {
    fn default() -> Self {
        Self {
            drill: DrillParams::default(),
            panels: reference_cell_panels(),
        }
    }
}

impl DrillConfig {
    /// Checks the drill and every panel (field names `drill.*`, `panels[i].*`).
    pub fn validate(&self) -> Result<(), PlantError> {
        self.drill.validate()?;
        if self.panels.len() > 64 {
            return Err(PlantError::invalid("panels", self.panels.len(), "at most 64 panels"));
        }
        for (i, panel) in self.panels.iter().enumerate() {
            panel.validate_named(&format!("panels[{i}]"))?;
        }
        Ok(())
    }
}

/// The quasi-static thrust and torque law of one bit in one material (no ripple, `w = 1`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ThrustModel {
    /// `k_f` [N/mm^2].
    pub thrust_coefficient: f64,
    /// `F_0` \[N\].
    pub thrust_offset: f64,
    /// `u` [N/mm^2].
    pub specific_cutting_energy: f64,
    /// `M_0` \[Nm\].
    pub torque_offset: f64,
    /// `D` \[m\].
    pub bit_diameter: f64,
    /// \[rpm\].
    pub spindle_speed_rpm: f64,
}

impl ThrustModel {
    /// The thrust and torque model of `drill` in `material`.
    pub fn new(drill: &DrillParams, material: &PlywoodParams) -> Self {
        Self {
            thrust_coefficient: material.thrust_coefficient,
            thrust_offset: material.thrust_offset,
            specific_cutting_energy: material.specific_cutting_energy,
            torque_offset: material.torque_offset,
            bit_diameter: drill.bit_diameter,
            spindle_speed_rpm: drill.spindle_speed_rpm,
        }
    }

    /// Spindle speed [rev/s].
    pub fn rev_per_s(&self) -> f64 {
        self.spindle_speed_rpm / 60.0
    }

    /// `c_f = k_f D / n_s` [Ns/m]: thrust per feed rate above `F_0` (5.5 kNs/m by default).
    pub fn feed_coefficient(&self) -> f64 {
        self.thrust_coefficient * 1e6 * self.bit_diameter / self.rev_per_s()
    }

    /// Feed per revolution [mm/rev] at a feed rate [m/s].
    pub fn feed_per_rev_mm(&self, feed_rate: f64) -> f64 {
        feed_rate * 1e3 / self.rev_per_s()
    }

    /// Thrust \[N\] at a steady feed rate [m/s]: `F_0 + k_f D f_r`.
    pub fn thrust(&self, feed_rate: f64) -> f64 {
        self.thrust_offset + self.feed_coefficient() * feed_rate.max(0.0)
    }

    /// Steady feed rate [m/s] under a thrust \[N\]: `(F - F_0) / (k_f D) * n_s` (zero below `F_0`).
    pub fn feed_rate(&self, thrust: f64) -> f64 {
        (thrust - self.thrust_offset).max(0.0) / self.feed_coefficient()
    }

    /// Cutting torque \[Nm\] at a steady feed rate [m/s]: `M_0 + u D^2 f_r / 8`.
    pub fn torque(&self, feed_rate: f64) -> f64 {
        self.torque_offset + self.feed_torque(feed_rate.max(0.0) / self.rev_per_s())
    }

    /// Feed-dependent torque part [Nm] at a feed per revolution [m/rev].
    fn feed_torque(&self, feed_per_rev: f64) -> f64 {
        self.specific_cutting_energy * 1e6 * self.bit_diameter * self.bit_diameter * feed_per_rev / 8.0
    }

    /// Steady feed rate [m/s] of a drill pushed with `push` \[N\] against the thrust while the
    /// carrier adds a viscous resistance `damping` [Ns/m]: `(push - F_0) / (c_f + damping)`.
    pub fn steady_feed(&self, push: f64, damping: f64) -> f64 {
        (push - self.thrust_offset).max(0.0) / (self.feed_coefficient() + damping.max(0.0))
    }
}

/// A hole in a panel.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Hole {
    /// Where the hole axis pierces the front surface, base frame \[m\].
    pub entry: Vector3<f64>,
    /// Unit hole axis, into the panel (the drill axis when the hole was started).
    pub direction: Vector3<f64>,
    /// Cut depth along `direction` \[m\].
    pub depth: f64,
    /// Length of the axis inside the panel `T / cos(theta)` \[m\].
    pub through_length: f64,
    /// `direction . (-normal)`.
    pub cos_entry: f64,
    /// The bit has broken through the back surface.
    pub through: bool,
}

impl Hole {
    fn empty() -> Self {
        Hole {
            entry: Vector3::zeros(),
            direction: Vector3::z(),
            depth: 0.0,
            through_length: 0.0,
            cos_entry: 1.0,
            through: false,
        }
    }
}

/// Drilling phase (thesis Figure 5.7, plus plain contact).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DrillPhase {
    /// No interaction (approach, or beyond the panel outside any hole).
    #[default]
    Free,
    /// Pressing on wood without cutting (spindle stopped, or the bit skids), or resting in a
    /// hole after a contact.
    Contact,
    /// The spinning bit bears on the bottom of its hole (cutting once the push exceeds `F_0`).
    Drilling,
    /// The cut is within the breakthrough zone or through, and the bit is not being pulled out.
    Breakthrough,
    /// The bit moves back out of a hole (faster than [`SPEED_EPS`]) without bearing on wood.
    Retracting,
}

impl DrillPhase {
    fn rank(self) -> u8 {
        match self {
            DrillPhase::Free => 0,
            DrillPhase::Contact => 1,
            DrillPhase::Retracting => 2,
            DrillPhase::Drilling | DrillPhase::Breakthrough => 3,
        }
    }
}

/// What the drill model needs each step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DrillInput {
    /// Time \[s\]; must not decrease between steps.
    pub t: f64,
    /// Drill tip (TCP) position, base frame \[m\].
    pub tip_pos: Vector3<f64>,
    /// Tip velocity, base frame [m/s].
    pub tip_vel: Vector3<f64>,
    /// Angular velocity of the drill, base frame [rad/s] (moment of the wall on a tilting bit).
    pub tip_ang_vel: Vector3<f64>,
    /// Drill axis (TCP z axis, into the panel), base frame; normalised by the model.
    pub axis: Vector3<f64>,
    /// The spindle runs (at the configured speed).
    pub spindle_on: bool,
}

impl DrillInput {
    /// Input from a position, velocity and axis, without angular velocity.
    pub fn new(t: f64, tip_pos: Vector3<f64>, tip_vel: Vector3<f64>, axis: Vector3<f64>, spindle_on: bool) -> Self {
        Self {
            t,
            tip_pos,
            tip_vel,
            tip_ang_vel: Vector3::zeros(),
            axis,
            spindle_on,
        }
    }

    /// Input from the plant's TCP pose and twist `[v; w]` (e.g. a [`crate::PlantOutput`]).
    pub fn from_tcp(t: f64, pos: &Vector3<f64>, rot: &Matrix3<f64>, twist: &Vector6<f64>, spindle_on: bool) -> Self {
        Self {
            t,
            tip_pos: *pos,
            tip_vel: Vector3::new(twist[0], twist[1], twist[2]),
            tip_ang_vel: Vector3::new(twist[3], twist[4], twist[5]),
            axis: rot.column(2).into_owned(),
            spindle_on,
        }
    }

    fn validate(&self) -> Result<(), PlantError> {
        let ok = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
        if !self.t.is_finite() {
            check_finite("input.t", &[self.t])?;
        }
        if !ok(&self.tip_pos) {
            check_finite("input.tip_pos", self.tip_pos.as_slice())?;
        }
        if !ok(&self.tip_vel) {
            check_finite("input.tip_vel", self.tip_vel.as_slice())?;
        }
        if !ok(&self.tip_ang_vel) {
            check_finite("input.tip_ang_vel", self.tip_ang_vel.as_slice())?;
        }
        if !ok(&self.axis) {
            check_finite("input.axis", self.axis.as_slice())?;
        }
        if self.axis.norm() <= 1e-6 {
            return Err(PlantError::invalid(
                "input.axis",
                format!("{:?}", self.axis),
                "a non-zero vector",
            ));
        }
        Ok(())
    }
}

/// Diagnostics of one step, for the panel the bit interacts with (the most engaged one).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DrillState {
    /// What the bit does (free, contact, drilling, breakthrough, retracting).
    pub phase: DrillPhase,
    /// Index of the panel the bit interacts with.
    pub panel: Option<usize>,
    /// Index of the hole (in that panel) the bit is in.
    pub hole: Option<usize>,
    /// Cut depth of that hole along its axis \[m\].
    pub hole_depth: f64,
    /// Length of the hole axis inside the panel \[m\].
    pub through_length: f64,
    /// Depth of the tip below the entry point along the hole axis, or below the front surface
    /// when pressing on it \[m\].
    pub tip_depth: f64,
    /// Penetration into solid wood beyond the cut (the contact spring's compression) \[m\].
    pub penetration: f64,
    /// Tip velocity along the drill axis, positive into the panel [m/s].
    pub feed_rate: f64,
    /// Rate at which the cut depth grows [m/s].
    pub cut_rate: f64,
    /// Cut feed per revolution [mm/rev].
    pub feed_per_rev: f64,
    /// Force of the workpiece against the feed `-F . a` \[N\] (with ripple and noise).
    pub thrust: f64,
    /// Quasi-static contact force of the wood ahead of the bit (without ripple) \[N\].
    pub contact_force: f64,
    /// Reaction torque about the drill axis, positive against the spindle's rotation \[Nm\].
    pub torque: f64,
    /// Breakthrough factor `w` (1 = full thrust, 0 = through).
    pub breakthrough_factor: f64,
    /// The hole is through.
    pub through: bool,
    /// Spindle angle \[rad\] in `[0, 2 pi)`.
    pub spindle_angle: f64,
}

/// The wrench on the bit and the diagnostics.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct DrillOutput {
    /// `[force; torque]` the workpiece exerts on the bit, base frame, about the TCP [N; Nm]
    /// (add it to the plant's `tcp_wrench`).
    pub wrench: Vector6<f64>,
    /// Diagnostics of the step.
    pub state: DrillState,
}

#[derive(Debug, Clone)]
struct PanelSim {
    panel: Panel,
    thrust: ThrustModel,
    holes: [Hole; MAX_HOLES_PER_PANEL],
    n_holes: usize,
    current: Option<usize>,
    phase: DrillPhase,
}

/// Per-step kinematics and spindle state shared by the panels.
struct StepCtx {
    tip: Vector3<f64>,
    vel: Vector3<f64>,
    omega: Vector3<f64>,
    axis: Vector3<f64>,
    dt: f64,
    spindle: bool,
    cos_phi: f64,
    sin_phi: f64,
    thrust_factor: f64,
    torque_factor: f64,
}

struct Contribution {
    force: Vector3<f64>,
    torque: Vector3<f64>,
    state: DrillState,
}

impl Contribution {
    fn free() -> Self {
        Self {
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
            state: DrillState::default(),
        }
    }
}

/// The drill/plywood interaction model over a set of panels (see the module documentation).
#[derive(Debug, Clone)]
pub struct DrillModel {
    params: DrillParams,
    panels: Vec<PanelSim>,
    rng: ChaCha8Rng,
    spindle_angle: f64,
    last_t: Option<f64>,
    output: DrillOutput,
}

impl DrillModel {
    /// A model of the configured drill and panels (validated), with no holes yet.
    pub fn new(config: &DrillConfig) -> Result<Self, PlantError> {
        config.validate()?;
        let panels = config
            .panels
            .iter()
            .map(|p| PanelSim {
                panel: *p,
                thrust: ThrustModel::new(&config.drill, &p.material),
                holes: [Hole::empty(); MAX_HOLES_PER_PANEL],
                n_holes: 0,
                current: None,
                phase: DrillPhase::Free,
            })
            .collect();
        Ok(Self {
            params: config.drill,
            panels,
            rng: ChaCha8Rng::seed_from_u64(config.drill.seed),
            spindle_angle: 0.0,
            last_t: None,
            output: DrillOutput::default(),
        })
    }

    /// A model of one drill and the given panels.
    pub fn with_panels(drill: DrillParams, panels: &[Panel]) -> Result<Self, PlantError> {
        Self::new(&DrillConfig {
            drill,
            panels: panels.to_vec(),
        })
    }

    /// The drill's parameters.
    pub fn params(&self) -> &DrillParams {
        &self.params
    }

    /// Number of panels.
    pub fn num_panels(&self) -> usize {
        self.panels.len()
    }

    /// Panel `i`, if there is one.
    pub fn panel(&self, i: usize) -> Option<&Panel> {
        self.panels.get(i).map(|p| &p.panel)
    }

    /// The thrust law of panel `i`'s material with this drill.
    pub fn thrust_model(&self, i: usize) -> Option<&ThrustModel> {
        self.panels.get(i).map(|p| &p.thrust)
    }

    /// The holes of panel `i` (empty for an unknown panel).
    pub fn holes(&self, i: usize) -> &[Hole] {
        self.panels.get(i).map_or(&[][..], |p| &p.holes[..p.n_holes])
    }

    /// The output of the last step.
    pub fn output(&self) -> &DrillOutput {
        &self.output
    }

    /// Forgets all holes, the time and the spindle angle, and restarts the noise stream.
    pub fn reset(&mut self) {
        for p in &mut self.panels {
            p.n_holes = 0;
            p.current = None;
            p.phase = DrillPhase::Free;
        }
        self.rng = ChaCha8Rng::seed_from_u64(self.params.seed);
        self.spindle_angle = 0.0;
        self.last_t = None;
        self.output = DrillOutput::default();
    }

    /// The wrench the panels exert on the bit at `input`, advancing the holes' cut depths over
    /// the time since the last step (zero on the first). A non-finite input, a zero axis or a
    /// decreasing time returns an error and leaves the model unchanged. Allocates nothing.
    pub fn step(&mut self, input: &DrillInput) -> Result<&DrillOutput, PlantError> {
        input.validate()?;
        let dt = match self.last_t {
            None => 0.0,
            Some(t0) if input.t < t0 => {
                return Err(PlantError::invalid(
                    "input.t",
                    format!("{} s", input.t),
                    format!(">= the previous step's time {t0} s"),
                ))
            }
            Some(t0) => (input.t - t0).min(MAX_DT),
        };
        self.last_t = Some(input.t);
        let p = self.params;
        if input.spindle_on {
            self.spindle_angle = (self.spindle_angle + TAU * p.spindle_frequency() * dt).rem_euclid(TAU);
        }
        let phi = self.spindle_angle;
        // Two draws every step, whatever the state: the stream depends on the step count only.
        let n1: f64 = StandardNormal.sample(&mut self.rng);
        let n2: f64 = StandardNormal.sample(&mut self.rng);
        let ripple = 1.0 + p.ripple_1x * phi.sin() + p.ripple_2x * (2.0 * phi).sin();
        let clamp3 = |v: &Vector3<f64>, lim: f64| v.map(|x| x.clamp(-lim, lim));
        let ctx = StepCtx {
            tip: clamp3(&input.tip_pos, POSITION_LIMIT),
            vel: clamp3(&input.tip_vel, VELOCITY_LIMIT),
            omega: clamp3(&input.tip_ang_vel, VELOCITY_LIMIT),
            axis: input.axis / input.axis.norm(),
            dt,
            spindle: input.spindle_on,
            cos_phi: phi.cos(),
            sin_phi: phi.sin(),
            thrust_factor: (ripple + p.noise_std * n1).max(0.0),
            torque_factor: (ripple + p.noise_std * n2).max(0.0),
        };
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        let mut state = DrillState::default();
        for (i, ps) in self.panels.iter_mut().enumerate() {
            let c = ps.step(&p, &ctx);
            force += c.force;
            torque += c.torque;
            if c.state.phase.rank() > state.phase.rank() {
                state = c.state;
                state.panel = Some(i);
            }
        }
        let limit = |v: Vector3<f64>, max: f64| {
            let n = v.norm();
            if n > max {
                v * (max / n)
            } else {
                v
            }
        };
        let force = limit(force, p.max_force);
        let torque = limit(torque, p.max_torque);
        state.feed_rate = ctx.vel.dot(&ctx.axis);
        state.thrust = -force.dot(&ctx.axis);
        state.spindle_angle = phi;
        self.output = DrillOutput {
            wrench: Vector6::new(force.x, force.y, force.z, torque.x, torque.y, torque.z),
            state,
        };
        Ok(&self.output)
    }
}

impl PanelSim {
    fn step(&mut self, p: &DrillParams, c: &StepCtx) -> Contribution {
        let radius = 0.5 * p.bit_diameter;
        if let Some(i) = self.current {
            let h = &self.holes[i];
            if (c.tip - h.entry).dot(&h.direction) <= 0.0 {
                self.current = None;
            }
        }
        if self.current.is_none() {
            self.current = self.holes[..self.n_holes].iter().position(|h| {
                let r = c.tip - h.entry;
                let x = r.dot(&h.direction);
                x > 0.0 && (r - x * h.direction).norm() < radius
            });
        }
        if let Some(i) = self.current {
            return self.hole_contact(i, p, c);
        }
        if !self.panel.contains(&c.tip) {
            self.phase = DrillPhase::Free;
            return Contribution::free();
        }
        let n = self.panel.normal;
        let s = -(c.tip - self.panel.center).dot(&n);
        let cos_entry = -c.axis.dot(&n);
        if c.spindle && cos_entry >= MIN_ENTRY_COS && self.n_holes < MAX_HOLES_PER_PANEL {
            // The spinning bit bites: a hole starts where the drill axis through the tip
            // pierces the front surface.
            self.holes[self.n_holes] = Hole {
                entry: c.tip - (s / cos_entry) * c.axis,
                direction: c.axis,
                depth: 0.0,
                through_length: self.panel.thickness / cos_entry,
                cos_entry,
                through: false,
            };
            self.current = Some(self.n_holes);
            self.n_holes += 1;
            return self.hole_contact(self.n_holes - 1, p, c);
        }
        // Surface contact: frictionless penalty spring-damper along the normal.
        let m = &self.panel.material;
        let f = (m.contact_stiffness * s - m.contact_damping * c.vel.dot(&n)).max(0.0);
        self.phase = DrillPhase::Contact;
        Contribution {
            force: f * n,
            torque: Vector3::zeros(),
            state: DrillState {
                phase: DrillPhase::Contact,
                tip_depth: s,
                penetration: s,
                contact_force: f,
                breakthrough_factor: 1.0,
                ..DrillState::default()
            },
        }
    }

    fn hole_contact(&mut self, i: usize, p: &DrillParams, c: &StepCtx) -> Contribution {
        let m = self.panel.material;
        let tm = self.thrust;
        let thickness = self.panel.thickness;
        let h = &mut self.holes[i];
        let d = h.direction;
        let x = (c.tip - h.entry).dot(&d);
        let xd = c.vel.dot(&d);
        let (mut fc, mut rate, mut w) = (0.0, 0.0, 0.0);
        if !h.through {
            w = breakthrough_factor(h.depth * h.cos_entry, thickness, m.breakthrough_zone);
            let f_trial = m.contact_stiffness * (x - h.depth) + m.contact_damping * xd;
            if c.spindle && c.dt > 0.0 && x > h.depth && f_trial > w * m.thrust_offset {
                // Backward Euler on the cut depth (see the module documentation).
                let denom = w * tm.feed_coefficient() + m.contact_stiffness * c.dt + m.contact_damping;
                let trial = h.depth + c.dt * (f_trial - w * m.thrust_offset) / denom;
                let depth = trial.min(x).min(h.through_length);
                rate = (depth - h.depth) / c.dt;
                h.depth = depth;
                if h.depth >= h.through_length {
                    h.through = true;
                }
            }
            if !h.through && x > h.depth {
                fc = (m.contact_stiffness * (x - h.depth) + m.contact_damping * (xd - rate)).max(0.0);
            }
        }
        let bearing = fc > 0.0;
        let mut force = Vector3::zeros();
        let mut torque = Vector3::zeros();
        let mut axial_torque = 0.0;
        if bearing {
            if c.spindle {
                force -= fc * c.thrust_factor * d;
                // Lateral force rotating with the spindle about +a (right-handed).
                let e1 = perpendicular(&c.axis, &self.panel.u_axis, &self.panel.v_axis());
                let e2 = c.axis.cross(&e1);
                force += p.lateral_ratio * fc * (c.cos_phi * e1 + c.sin_phi * e2);
                let m0 = m.torque_offset * (fc / m.thrust_offset).min(w);
                axial_torque = (m0 + w * tm.feed_torque(rate / tm.rev_per_s())) * c.torque_factor;
            } else {
                force -= fc * d;
            }
        }
        let hole_end = if h.through { h.through_length } else { h.depth };
        let lambda = x.min(hole_end).max(0.0);
        if lambda > 0.0 {
            // Wall: Winkler foundation on the radial offset of the bit axis, two Gauss points.
            let cos_ad = c.axis.dot(&d).max(MIN_ENTRY_COS);
            let g = 0.5 / 3f64.sqrt();
            for xi in [(0.5 - g) * lambda, (0.5 + g) * lambda] {
                let arm = c.axis * ((xi - x) / cos_ad);
                let off = c.tip + arm - h.entry;
                let rho = off - off.dot(&d) * d;
                let vq = c.vel + c.omega.cross(&arm);
                let rho_dot = vq - vq.dot(&d) * d;
                let fw = -(0.5 * lambda) * (m.wall_stiffness * rho + m.wall_damping * rho_dot);
                force += fw;
                torque += arm.cross(&fw);
            }
            if !bearing {
                let drag = m.hole_friction * lambda;
                force -= drag * (xd / SPEED_EPS).tanh() * d;
                if c.spindle {
                    // The margins rubbing the wall.
                    axial_torque += drag * 0.5 * p.bit_diameter;
                }
            }
        }
        torque -= axial_torque * c.axis;
        let phase = if h.through {
            if xd < -SPEED_EPS {
                DrillPhase::Retracting
            } else {
                DrillPhase::Breakthrough
            }
        } else if bearing {
            match (c.spindle, w < 1.0) {
                (true, true) => DrillPhase::Breakthrough,
                (true, false) => DrillPhase::Drilling,
                (false, _) => DrillPhase::Contact,
            }
        } else if xd < -SPEED_EPS {
            DrillPhase::Retracting
        } else {
            match self.phase {
                DrillPhase::Drilling | DrillPhase::Breakthrough | DrillPhase::Retracting => self.phase,
                _ => DrillPhase::Contact,
            }
        };
        self.phase = phase;
        Contribution {
            force,
            torque,
            state: DrillState {
                phase,
                panel: None,
                hole: Some(i),
                hole_depth: h.depth,
                through_length: h.through_length,
                tip_depth: x,
                penetration: if bearing { x - h.depth } else { 0.0 },
                feed_rate: 0.0,
                cut_rate: rate,
                feed_per_rev: tm.feed_per_rev_mm(rate),
                thrust: 0.0,
                contact_force: fc,
                torque: axial_torque,
                breakthrough_factor: w,
                through: h.through,
                spindle_angle: 0.0,
            },
        }
    }
}

/// A unit vector perpendicular to the unit `axis`: `hint` projected, or `other` if `hint` is
/// (nearly) parallel to it; `hint` and `other` are orthonormal.
fn perpendicular(axis: &Vector3<f64>, hint: &Vector3<f64>, other: &Vector3<f64>) -> Vector3<f64> {
    let a = hint - hint.dot(axis) * axis;
    let b = other - other.dot(axis) * axis;
    if a.norm() >= b.norm() {
        a.normalize()
    } else {
        b.normalize()
    }
}

/// `w(depth)`: 1 until `thickness - zone`, smoothstep down to 0 at `thickness`.
fn breakthrough_factor(depth: f64, thickness: f64, zone: f64) -> f64 {
    let z = zone.min(thickness).max(1e-9);
    let s = ((depth - (thickness - z)) / z).clamp(0.0, 1.0);
    1.0 - s * s * (3.0 - 2.0 * s)
}

fn check_range(prefix: &str, field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<(), PlantError> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(PlantError::invalid(
            format!("{prefix}.{field}"),
            format!("{v}{unit}"),
            format!("{lo} ..= {hi}{unit}"),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn breakthrough_factor_is_smooth_and_bounded() {
        assert_eq!(breakthrough_factor(0.0, 0.018, 0.0015), 1.0);
        assert_eq!(breakthrough_factor(0.0165, 0.018, 0.0015), 1.0);
        assert!((breakthrough_factor(0.01725, 0.018, 0.0015) - 0.5).abs() < 1e-12);
        assert_eq!(breakthrough_factor(0.018, 0.018, 0.0015), 0.0);
        assert_eq!(breakthrough_factor(1.0, 0.018, 0.0015), 0.0);
    }

    #[test]
    fn default_thrust_law_is_in_the_hand_feed_range() {
        let tm = ThrustModel::new(&DrillParams::default(), &PlywoodParams::default());
        let (lo, hi) = (tm.thrust(2e-3), tm.thrust(8e-3));
        assert!((20.0..30.0).contains(&lo) && (50.0..62.0).contains(&hi), "{lo} {hi}");
        assert!((tm.feed_rate(tm.thrust(5e-3)) - 5e-3).abs() < 1e-15);
        let m = tm.torque(5e-3);
        assert!((0.4..1.0).contains(&m), "{m}");
    }
}
