// Path Snap-In drilling (thesis Section 5.2, Figures 5.5-5.8, Table A.4).
//
// Three holes in one run. The drill starts unsnapped (4 cm before hole 1 but turned 35 deg
// about its axis, mu_1 < 1e-4); the operator guides it by
// hand (gravity compensation with damping far from the paths) toward each drilling path,
// aiming roughly (1 cm beside the path, 2 deg off its orientation), lets the Snap-In pull the
// drill into the tube (mu_i > 0.95: snapped), drills the hole (approach, drilling against the
// thrust, breakthrough, retract: Figure 5.7), pulls the drill back out of the tube along the
// drill axis (mu_i < 0.05: released) and moves on.

let drill_force = variable("drill_force", 35.0); // N along the drill axis
let aim_offset = variable("aim_offset", 0.01);   // m beside the path
let aim_tilt = variable("aim_tilt", 2.0);        // deg off the path orientation

mode("snap_in", "snap_in");
// The joints 4 cm before hole 1 (docs/cell.md) with joint 7 turned by 35 deg.
start_joints_deg([-27.4, 38.7, -1.9, -75.8, 1.3, 65.5, 5.5]);
run(0.5);
expect(active_path() == -1, "starts away from every path");

// Guide the drill to `pos` with orientation `euler`, through an optional waypoint.
fn guide(pos, euler, secs) {
    move_to(pos, euler, secs);
    wait_move(secs + 1.0);
}

// Snap into path p from its start (aiming off by offset/tilt), drill, pull out.
fn snap_drill_release(p, via, drill_force, aim_offset, aim_tilt) {
    let e = path_euler(p);
    let axis = path_axis(p);
    // A direction across the path (axis x z, or y for a vertical path), to aim beside it.
    let side = if axis[2].abs() > 0.9 { [0.0, 1.0, 0.0] } else {
        let c = [axis[1], -axis[0], 0.0];
        let n = (c[0] * c[0] + c[1] * c[1]).sqrt();
        [c[0] / n, c[1] / n, 0.0]
    };
    // Aim 1 cm into the tube (5 cm before the hole), beside the path.
    let start = path_point(p, 0.01);
    let aim = [start[0] + aim_offset * side[0], start[1] + aim_offset * side[1], start[2] + aim_offset * side[2]];
    if via.len() == 3 {
        guide(via, e, 2.5);
    }
    let tilted = [e[0], e[1] + aim_tilt, e[2]];
    move_to(aim, tilted, 3.0);
    wait_move(4.0);
    // Let go: the Snap-In pulls the drill onto the path.
    release();
    let snapped = wait_until(|| mu(p) > 0.98, 3.0);
    expect(snapped, `snapped into ${path_name(p)}`);
    // Let the robot centre the drill on the path, then take hold of it again.
    run(1.0);
    grab();
    let r = drill_hole(#{ force: drill_force });
    expect(r.through, `${path_name(p)} drilled through`);
    // Pull the drill back out of the tube along the drill axis: released.
    move_tip_to(path_point(p, -0.12), 2.5);
    let released = wait_until(|| mu(p) < 0.05, 4.0);
    expect(released, `released from ${path_name(p)}`);
    wait_move(2.0);
}

snap_drill_release(0, [0.55, -0.30, 0.40], drill_force, aim_offset, aim_tilt);
snap_drill_release(1, [0.58, -0.05, 0.70], drill_force, aim_offset, aim_tilt);
snap_drill_release(2, [0.62, 0.15, 0.55], drill_force, aim_offset, aim_tilt);
release();
run(1.0);

for p in 0..3 {
    expect_above(active_time(p), 1.0, `${path_name(p)} was active`);
    expect_below(max_transversal_error(p), 0.005, `${path_name(p)}: transversal error while drilling [m]`);
    expect_below(max_rotation_error(p), 0.01, `${path_name(p)}: rotation error while drilling`);
}
expect(snap_count() >= 3, "at least three snap-ins");
expect(holes_drilled() == 3, "three holes");
expect_below(max_torque_step(), 2.0, "largest per-step torque change [Nm]");
