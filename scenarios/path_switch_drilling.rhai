// Path Switch drilling (thesis Section 5.3, Figures 5.9-5.11, Table A.5).
//
// Three holes, one in each panel of the reference cell, with the Path Switch: the drill is
// always held on a drilling path (PFC) or carried between two paths (TTC). The operator drills
// hole 1, pulls the drill back along the path, and pushes sideways toward the next path
// (transversal to the active path, bracing the drill along it) until the belief system starts
// the transition (Figure 5.10: the push rises, b_i' reaches b_th = 0.8, the operator keeps
// pushing for another 2 s, then lets go); then drills the next hole.
//
// Where the operator pushes from matters in this cell: the new path's target point is the
// closest point of that path inside the 45 deg cone around the push (4.30). From 4 cm above
// hole 1 that is the far end of path 2, behind panel 2; from 50 cm above the table (26 cm
// above the end of path 1) it is 3.6 cm in front of panel 2's surface. From 10 cm in front of
// hole 2 the transition to path 3 clears panel 2's edge.

let push_force = variable("push_force", 50.0);   // N; the belief needs more than f_h,t / 2 = 40 N
// From 10 cm in front of hole 2 the closest point of path 3 lies 38 deg out of the plane
// transversal to path 2, the plane the push acts in (along path 2 the robot yields, so that
// is all of the push it feels). A switching force S = 80 N at angle a from a push F wins
// (4.38) only when |F - S| < F, i.e. F > S / (2 cos a): 51 N at 38 deg, and 55 N at the 44 deg
// the angle grows to when the push deflects the TCP by F/K (5 cm with tau_ext feedback).
let push_force_hole3 = variable("push_force_hole3", 60.0); // N
let drill_force = variable("drill_force", 35.0); // N along the drill axis

mode("path_switch", "path_switch");
start_before_hole(1);

run(1.0);
expect(active_name() == "hole1", "the Path Switch starts on the closest path, hole1");

// Hole 1.
grab();
let r = drill_hole(#{ force: drill_force });
expect(r.through, "hole 1 drilled through");

// Pull back up along path 1 to 0.50 m (the robot keeps the drill on the path's line).
move_tip_to([0.55, -0.30, 0.50], 3.0);
wait_move(5.0);
run(0.5);

// Push toward path 2.
let ok = switch_to("hole2", #{ force: push_force });
expect(ok, "switched to hole2 by a push");
expect(active_name() == "hole2", "hole2 active after the transition");

// Hole 2.
grab();
let r = drill_hole(#{ force: drill_force });
expect(r.through, "hole 2 drilled through");

// Back to 10 cm in front of hole 2, then push toward path 3.
move_tip_to(path_point("hole2", -0.04), 2.0);
wait_move(4.0);
run(0.5);
let ok = switch_to("hole3", #{ force: push_force_hole3 });
expect(ok, "switched to hole3 by a push");

// Hole 3.
grab();
let r = drill_hole(#{ force: drill_force });
expect(r.through, "hole 3 drilled through");
run(1.0);

// The thesis's figures (Section 5.3): errors while drilling, smooth torques.
for p in 0..3 {
    expect_above(active_time(p), 1.0, `${path_name(p)} was active`);
    expect_below(max_transversal_error(p), 0.005, `${path_name(p)}: transversal error while drilling [m]`);
    expect_below(max_rotation_error(p), 0.01, `${path_name(p)}: rotation error while drilling`);
}
expect(switch_count() >= 2, "at least two switches");
expect(holes_drilled() == 3, "three holes");
expect_below(max_torque_step(), 2.0, "largest per-step torque change [Nm]");
