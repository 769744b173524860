// Path Switch (Section 4.2): a push ramped at 20 N/s to 50 N transversal to the active path
// toward another one starts a transition shortly after the estimated push's component along
// the switching force S (|S| = f_h,t = 80 N) passes |S| / 2 = 40 N (docs/thesis.md), plus ~0.14 s for
// the belief to reach b_th. Here S points 18 deg off the horizontal push (toward the cone's
// target point, (4.30)) and the bracing hand adds ~9 N downward, so the component reaches 40 N
// about 2.3 s into the push (at ~46 N); measured: the transition starts 2.47 s after the push
// began. The window below guards that the push switches, neither at once nor late; the
// belief rate itself is pinned by the closed-loop test of a steady 60 N push (control crate,
// 76 ms vs the predicted 77 ms). At the end the new path is active with the drill on it.
mode("path_switch", "path_switch");
start_before_hole(1);
run(1.0);
grab();
move_tip_to([0.55, -0.30, 0.50], 3.0);
wait_move(4.0);
run(0.5);
let t_push = time();
expect(switch_to("hole2", #{ force: 50.0, rate: 20.0 }), "switched to hole2");
let ev = switch_events();
expect(ev.len() == 1, "one transition");
let delay = ev[0].t0 - t_push;
expect_above(delay, 2.0, "transition start after the push began [s]");
expect_below(delay, 3.0, "transition start after the push began [s]");
expect(active_name() == "hole2", "hole2 active");
run(1.0);
expect_below(transversal_error("hole2"), 0.001, "on the new path [m]");
expect_below(max_torque_step(), 2.0, "per-step torque change [Nm]");
