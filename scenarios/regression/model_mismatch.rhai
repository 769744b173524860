// Model mismatch: the controller uses the nominal inertias (lbrstack_cad) while the plant is
// Drake's iiwa (drake_menagerie): the Snap-In still locks and a hole is drilled. The gravity
// error the controller does not know about acts like a constant external wrench: measured, a
// static offset of 1.4 mm and ||eps|| = 0.011 before drilling (0 with matched models), up to
// 0.0195 while drilling (0.0075 matched), above the thesis's 0.01: the bound checked here is
// 0.025, the offset plus the drilling error of the matched models with a margin. With
// `--set identify=true` the base gravity parameters and the load data are identified first
// (payload_identification): 0.004 mm and 0.00003 before drilling, 0.45 mm and 0.0075 while
// drilling, within the thesis's bounds.
let identify = variable("identify", false);
configure("payload_identification", identify);
plant_inertia("drake_menagerie");
controller_inertia("lbrstack_cad");
mode("snap_in", "snap_in");
start_before_hole(1);
run(2.0);
if identify {
    expect_below(transversal_error(0), 0.0002, "offset at rest, identified [m]");
    expect_below(rotation_error(0), 0.001, "rotation offset at rest, identified");
} else {
    expect_above(transversal_error(0), 0.001, "offset at rest from the gravity error [m]");
    expect_above(rotation_error(0), 0.01, "rotation offset at rest from the gravity error");
}
expect_above(mu(0), 0.98, "locked despite the mismatch");
grab();
let r = drill_hole(#{ force: 35.0 });
expect(r.through, "hole drilled");
expect_below(max_transversal_error(0), 0.005, "transversal error while drilling [m]");
if identify {
    expect_below(max_rotation_error(0), 0.01, "rotation error while drilling (thesis 0.01)");
} else {
    expect_below(max_rotation_error(0), 0.025, "rotation error while drilling (mismatch offset included)");
    expect_above(max_rotation_error(0), 0.015, "rotation error while drilling above the thesis's 0.01");
}
expect_below(max_torque_step(), 2.0, "per-step torque change [Nm]");
