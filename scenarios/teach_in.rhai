// Teach-in with the Orientation Snap (thesis Section 5.1, Figures 5.2-5.4, Table A.3).
//
// The controller snaps the drill's orientation into the grid (N_phi, N_theta, N_psi) =
// (4, 5, 4): 56 orientations, 90 deg steps in phi and psi and 45 deg in theta (panel 2 needs
// the 45 deg step). Translation is free and only damped. For each panel the operator
//   1. brings the drill near the panel, turning it to about 3 deg from the drilling
//      orientation (Figure 5.3: (1) -> (2), (2) -> (3), (4) -> (5)),
//   2. relaxes the wrist so the Orientation Snap pulls the drill into the grid orientation,
//   3. takes hold again and guides the tip onto the hole on the panel's surface (the snap
//      keeps the orientation), and
//   4. records the pose: a drilling path along the drill axis from 6 cm before to 4 cm past
//      the taught point (Section 5.1).
// The taught paths are written to taught_tasks.json in the output directory; the drilling
// scenarios can load it with `--set tasks=...` (see scenarios/README.md).

let aim_error = variable("aim_error", 3.0); // deg: how far from the grid orientation the operator turns

mode("orientation_snap", "teach_in");
orientation_grid(4, 5, 4);
clear_paths();
// Above panel 1 (the joints 4 cm before hole 1 of the reference cell (docs/cell.md), with joint 5 turned by
// 25 deg): the drill is tilted off the grid, so no orientation is snapped.
start_joints_deg([-27.4, 38.7, -1.9, -75.8, 26.3, 65.5, -29.5]);
run(1.0);
expect(orientation_active() == "", "starts with no orientation snapped");

fn teach_hole(n, via, aim_error) {
    let h = hole_pos(n);
    let e = hole_euler(n);
    let a = hole_axis(n);
    // Turn the drill toward the new orientation first (out of the current snap), then move
    // it up and over (a straight pull from panel to panel would stretch the arm into joint
    // 6's limit).
    if via.len() == 3 {
        turn_to(e, 3.0);
        wait_move(4.0);
        move_to(via, e, 3.0);
        wait_move(4.0);
    }
    // 1. Near the panel (8 cm before the hole), turned close to the drilling orientation.
    let near = [h[0] - 0.08 * a[0], h[1] - 0.08 * a[1], h[2] - 0.08 * a[2]];
    move_to(near, e, 3.0);
    wait_move(4.0);
    turn_by([aim_error, 0.0, 0.0], 1.0);
    wait_move(2.0);
    // 2. Relax the wrist: the Orientation Snap turns the drill into the grid orientation.
    hold_orientation(false);
    let snapped = wait_until(|| orientation_mu(e) > 0.99, 3.0);
    expect(snapped, `orientation of panel ${n} snapped`);
    run(0.5);
    // 3. Hold the drill again and bring the tip onto the hole: the operator aims 2 mm into the
    //    panel, so the tip ends touching the surface (the panel stops it).
    grab();
    move_tip_to([h[0] + 0.002 * a[0], h[1] + 0.002 * a[1], h[2] + 0.002 * a[2]], 2.5);
    wait_move(3.5);
    run(0.5);
    // 4. Record.
    let t = teach(`hole${n}`);
    expect_below(t.position_error_mm, 1.0, `taught hole ${n}: position error [mm]`);
    expect_below(t.orientation_error_deg, 0.5, `taught hole ${n}: orientation error [deg]`);
    // Back off along the drill axis.
    move_tip_to(near, 1.5);
    wait_move(2.5);
}

teach_hole(1, [], aim_error);
teach_hole(2, [0.58, -0.05, 0.70], aim_error);
teach_hole(3, [0.62, 0.15, 0.55], aim_error);
move_by([-0.1, 0.0, 0.1], 2.0);
wait_move(3.0);
release();
run(0.5);

write_tasks("taught_tasks.json");
expect(taught_count() == 3, "three taught paths");
expect_below(max_torque_step(), 2.0, "largest per-step torque change [Nm]");
