// Payload centre-of-mass error: the drill's centre of mass is 2 cm further along the flange's
// x axis (towards the handle) than the controller's model says, before hole 3 under the
// Snap-In. Without identification the unknown moment (1.96 kg x 9.81 m/s^2 x 2 cm = 0.38 Nm)
// turns the drill out of the Snap-In tube: measured, 6 cm and ||eps|| = 0.71 after 2 s, mu
// near 0: it never locks. With `--set identify=true` (payload_identification) the drill stays
// on the path (0.007 mm, 0.0001) and hole 3 is drilled within the thesis's bounds (0.45 mm,
// 0.0073).
let identify = variable("identify", false);
configure("plant.tool_cog_error", [0.02, 0.0, 0.0]);
configure("payload_identification", identify);
mode("snap_in", "snap_in");
start_before_hole(3);
run(2.0);
if identify {
    expect_below(transversal_error(2), 0.0002, "offset at rest, identified [m]");
    expect_below(rotation_error(2), 0.001, "rotation offset at rest, identified");
    expect_above(mu(2), 0.98, "locked");
    grab();
    let r = drill_hole(#{ force: 35.0 });
    expect(r.through, "hole drilled");
    expect_below(max_transversal_error(2), 0.005, "transversal error while drilling [m] (thesis 5 mm)");
    expect_below(max_rotation_error(2), 0.01, "rotation error while drilling (thesis 0.01)");
} else {
    expect_above(transversal_error(2), 0.02, "the unknown moment turns the drill out of the tube [m]");
    expect_below(mu(2), 0.05, "not locked");
}
expect_below(max_torque_step(), 2.0, "per-step torque change [Nm]");
