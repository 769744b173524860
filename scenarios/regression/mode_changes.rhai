// Every run-time change of mode and preset is bumpless, in every call order.
//
// For each starting configuration (gravity compensation, Snap-In, Orientation Snap, Path
// Switch, path following) and each target mode with each preset (Tables A.3-A.5), the
// operator holds the drill 10-20 cm away from the paths (or, in the modes that hold a path,
// pulls it that way with the hand's full force), then the script changes the configuration:
// as one call `mode(name, preset)`, as `mode(name); preset(p)` and as `preset(p); mode(name)`.
// The commanded torque then changes by at most 2 Nm per 1 ms step; the joints stay at least
// 1 deg from their limits. A configuration that makes no sense is refused, naming the mode
// and the preset and why, and leaves the controller as it was: a path mode with the teach-in
// parameters (Table A.3 has no translational path impedance), and the Snap-In modes with the
// Path Switch parameters (k_r = 1000 breaks the rotational bound (4.20b): d0_r = 0.1 >= 0.08).

fn set_mode_only(m) {
    if m == "path_following" { mode("path_following", 0); } else { mode(m); }
}

// Whether a mode with a preset is a valid configuration (see the header).
fn valid(m, p) {
    if p == "teach_in" && m != "gravity_compensation" && m != "orientation_snap" { return false; }
    if p == "path_switch" && (m == "snap_in" || m == "orientation_snap") { return false; }
    true
}

let starts = [
    ["gravity_compensation", "snap_in"],
    ["snap_in", "snap_in"],
    ["orientation_snap", "teach_in"],
    ["path_switch", "path_switch"],
    ["path_following", "path_switch"],
];
let targets = ["gravity_compensation", "snap_in", "orientation_snap", "path_switch", "path_following"];
let presets = ["teach_in", "snap_in", "path_switch"];
let orders = ["together", "mode_first", "preset_first"];
// Where the operator holds the drill: 16 cm from path 1 (above and beside its start), the
// drill pointing down as on the paths.
let away = hole_pos(1);
away = [away[0] + 0.05, away[1] + 0.12, away[2] + 0.14];
let down = hole_euler(1);

let worst = 0.0;
let changes = 0;
let refused = 0;
let k = 0;
for s in starts {
    for target in targets {
        for p in presets {
            for order in orders {
                k += 1;
                // Free the drill and take it to the holding point.
                mode("gravity_compensation", "snap_in");
                move_to(away, down, 1.5);
                wait_move(3.0);
                // The starting configuration (the path modes enter a path and the hand keeps
                // pulling toward the holding point).
                if s[0] == "path_following" {
                    mode("path_following", 0);
                    preset(s[1]);
                } else {
                    mode(s[0], s[1]);
                }
                run(0.5);
                wait_until(|| !in_transition(), 6.0);
                run(0.3);
                let before = `${param("mode")} ${param("params.impedance.stiffness[1]")}`;
                let ok = valid(target, p);
                reset_torque_step_window();
                let got = "";
                try {
                    if order == "together" {
                        if target == "path_following" {
                            mode("path_following", 0);
                            preset(p);
                        } else {
                            mode(target, p);
                        }
                    } else if order == "mode_first" {
                        set_mode_only(target);
                        preset(p);
                    } else {
                        preset(p);
                        set_mode_only(target);
                    }
                    run(0.001);
                } catch (e) {
                    got = `${e}`;
                }
                if ok {
                    expect(got == "", `${s[0]}/${s[1]} -> ${target}/${p} (${order}) accepted: ${got}`);
                    changes += 1;
                } else {
                    refused += 1;
                    let pn = if p == "teach_in" { "teach_in" } else { "path_switch" };
                    expect(got.contains(pn) && got.contains("invalid"), `${s[0]}/${s[1]} -> ${target}/${p} (${order}) refused naming the preset and why: ${got}`);
                    // One call that names both is refused as a whole (with separate calls, a
                    // first call that is valid on its own has been applied).
                    if order == "together" && target != "path_following" {
                        let after = `${param("mode")} ${param("params.impedance.stiffness[1]")}`;
                        expect(after == before, `a refused change leaves mode and parameters: ${before} -> ${after}`);
                    }
                }
                // The change and what follows: an entry transition at most ~4 s.
                run(0.5);
                wait_until(|| !in_transition(), 6.0);
                run(0.5);
                let w = torque_step_window();
                if w > worst { worst = w; }
                expect_below(w, 2.0, `${s[0]}/${s[1]} -> ${target}/${p} (${order}): largest per-step torque change [Nm]`);
            }
        }
    }
}
note(`${changes} changes accepted, ${refused} refused; largest per-step torque change ${worst} Nm`);
expect(changes == 5 * 10 * 3 && refused == 5 * 5 * 3, `every combination tried: ${changes} accepted, ${refused} refused`);
expect_above(min_joint_margin_deg(), 1.0, "every joint at least 1 deg from its limit [deg]");
