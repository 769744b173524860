// Path Switch: a steady 35 N push toward another path (below f_h,t / 2 = 40 N) changes no
// belief (the worked prediction of docs/thesis.md): no switch.
mode("path_switch", "path_switch");
start_before_hole(1);
run(1.0);
grab();
move_tip_to([0.55, -0.30, 0.50], 3.0);
wait_move(4.0);
run(0.5);
push_toward("hole2", #{ force: 35.0, rate: 20.0, timeout: 8.0 });
wait_until(|| !pushing_toward(), 15.0);
run(1.0);
expect(switch_count() == 0 && !in_transition(), "no switch");
expect_above(belief(0), 0.99, "the belief stayed on hole1");
