// Path Snap-In from a release point beside the path, for parameter sweeps (examples/
// fmpy_sweep.py; bundled in the cell FMU as scenarios/sweep/snap_in_release.rhai).
//
// The drill starts unsnapped (4 cm before hole 1, turned 35 deg about its axis). The operator
// carries it 12 cm to the side, then guides it in 3 s to `offset` metres beside path 1 (2 cm
// into the tube, `tilt` degrees off the path orientation), holds it there until t = 6 s and
// lets go; the run ends `hold` seconds later. Whether and when the Snap-In pulls the drill onto the path depends on the release
// distance and on the weight (4.5): mu_t = 0.5 at d = snap.d0_t, slope snap.c_t. Read the
// outcome from the cell FMU's mu[1], distance[1], attraction[1] and snap_count.
let offset = variable("offset", 0.015); // m beside the path at the release
let tilt = variable("tilt", 3.0);       // deg off the path orientation
let hold = variable("hold", 3.0);       // s after letting go

mode("snap_in", "snap_in");
start_joints_deg([-27.4, 38.7, -1.9, -75.8, 1.3, 65.5, 5.5]);
run(0.5);
let e = path_euler(0);
let p = path_point(0, 0.02);
let start = tcp_pos();
move_tip_to([start[0] + 0.12, start[1], start[2]], 2.0);
run(2.0);
move_to([p[0] + offset, p[1], p[2]], [e[0], e[1] + tilt, e[2]], 3.0);
run(3.5);
note(`release at ${distance(0)} m from the path, mu = ${mu(0)}`);
release();
run(hold);
note(`end: ${distance(0)} m from the path, mu = ${mu(0)}, ${snap_count()} snap-ins`);
