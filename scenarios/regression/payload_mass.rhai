// Payload mass error: the drill is 25 % heavier than the controller's model says (2.45 kg, not
// 1.96 kg), the Snap-In holds the drill before hole 3 (drilling sideways, the weight across the
// drill axis) and drills it. Without identification the 0.49 kg the controller does not know
// about pulls the drill off the path like a constant external force: measured, 4.1 mm and
// ||eps|| = 0.016 at rest, 5.4 mm and 0.021 while drilling. With `--set identify=true` the
// load data are identified first (payload_identification): 0.005 mm and 0.0001 at rest,
// 0.4 mm and 0.0074 while drilling, as with a correct model.
let identify = variable("identify", false);
configure("plant.tool_mass_error", 0.25);
configure("payload_identification", identify);
mode("snap_in", "snap_in");
start_before_hole(3);
run(2.0);
if identify {
    expect_below(transversal_error(2), 0.0002, "offset at rest, identified [m]");
    expect_below(rotation_error(2), 0.001, "rotation offset at rest, identified");
} else {
    expect_above(transversal_error(2), 0.003, "offset at rest from the unknown mass [m]");
    expect_above(rotation_error(2), 0.012, "rotation offset at rest from the unknown mass");
}
expect_above(mu(2), 0.98, "locked");
grab();
let r = drill_hole(#{ force: 35.0 });
expect(r.through, "hole drilled");
if identify {
    expect_below(max_transversal_error(2), 0.005, "transversal error while drilling [m] (thesis 5 mm)");
    expect_below(max_rotation_error(2), 0.01, "rotation error while drilling (thesis 0.01)");
} else {
    expect_above(max_transversal_error(2), 0.005, "transversal error while drilling above the thesis's 5 mm [m]");
    expect_above(max_rotation_error(2), 0.015, "rotation error while drilling above the thesis's 0.01");
}
expect_below(max_torque_step(), 2.0, "per-step torque change [Nm]");
