"""The pathsnap_controller FMU as fmpy sees it: valid, the contract's variables and resources,
and coupled with the plant FMU by examples/fmpy_cosim.py the same closed loop as the native
plant + controller, bit for bit; the native Path Switch drilling scenario replayed through the
two FMUs from its recorded operator and drill wrench; exact FMU state save/restore of the
coupled run."""

import json
import math
import zipfile

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.validation import validate_fmu

N_SLOTS = 8


def test_validate_fmu_finds_no_problems(controller_fmu):
    problems = validate_fmu(controller_fmu)
    assert problems == [], "\n".join(problems)


def test_model_description_contract(controller_fmu):
    md = read_model_description(controller_fmu)
    assert md.coSimulation.modelIdentifier == "pathsnap_controller"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    by_name = {v.name: v for v in md.modelVariables}
    vec = lambda n, k: [f"{n}[{i}]" for i in range(1, k + 1)]
    expected = {
        "input": vec("q", 7) + vec("dq", 7) + vec("tau_ext", 7) + ["mode"],
        "output": vec("tau", 7) + ["active_path", "in_transition"] + vec("mu", N_SLOTS) + vec("belief", N_SLOTS)
        + vec("f_est", 6),
        "parameter": ["tasks", "preset", "inertia_set", "tool"],
    }
    for causality, names in expected.items():
        for name in names:
            assert name in by_name, name
            assert by_name[name].causality == causality, name
    assert by_name["mode"].type == "Integer" and by_name["active_path"].type == "Integer"
    assert by_name["in_transition"].type == "Boolean"
    assert by_name["tasks"].type == by_name["preset"].type == "String"
    assert by_name["preset"].start == "snap_in"
    assert by_name["k_t"].variability == "tunable"
    for v in md.modelVariables:
        assert v.description, f"{v.name} has no description"
        if v.type == "Real":
            assert v.unit, f"{v.name} has no unit"
    assert all(u.dependencies == [] for u in md.outputs), "no direct feed-through"
    assert float(md.defaultExperiment.stepSize) == 1e-3


def test_the_archive_bundles_the_drilling_tasks_and_the_presets(controller_fmu):
    with zipfile.ZipFile(controller_fmu) as z:
        names = set(z.namelist())
        for f in ["tasks_drilling.json", "presets/teach_in.json", "presets/snap_in.json", "presets/path_switch.json"]:
            assert f"resources/{f}" in names, f
        tasks = json.loads(z.read("resources/tasks_drilling.json"))
        preset = json.loads(z.read("resources/presets/path_switch.json"))
    assert [p["name"] for p in tasks["paths"]] == ["hole1", "hole2", "hole3"]
    assert preset["impedance"]["stiffness"][1] == 1000.0  # Table A.5


def _sideways_push(tasks, tcp, secs, dt=1e-3):
    """A 60 N push from `tcp` toward the closest point of the nearest other path, transversal to
    the start path: 0 until 0.5 s, ramp over 0.2 s, held until 2 s, ramp down over 0.2 s."""
    def closest(p):
        a, b = np.array(p["start"]), np.array(p["end"])
        s = np.clip(np.dot(tcp - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        return a + s * (b - a), (b - a) / np.linalg.norm(b - a)

    near = sorted((np.linalg.norm(closest(p)[0] - tcp), i) for i, p in enumerate(tasks["paths"]))
    start, other = near[0][1], near[1][1]
    _, tangent = closest(tasks["paths"][start])
    u = closest(tasks["paths"][other])[0] - tcp
    u /= np.linalg.norm(u)
    d = u - tangent * np.dot(tangent, u)
    d /= np.linalg.norm(d)
    rows = []
    for k in range(int(round(secs / dt)) + 1):
        t = k * dt
        f = 60.0 * (np.clip((t - 0.5) / 0.2, 0.0, 1.0) - np.clip((t - 2.0) / 0.2, 0.0, 1.0))
        rows.append((t, [f * d[0], f * d[1], f * d[2], 0.0, 0.0, 0.0]))
    return rows, (start, other)


@pytest.fixture(scope="module")
def push_csv(tmp_path_factory, fmu_dir, controller_fmu, fmpy_cosim):
    """The push of the Path Switch comparison as a CSV file."""
    with zipfile.ZipFile(controller_fmu) as z:
        tasks = json.loads(z.read("resources/tasks_drilling.json"))
    names, rows = fmpy_cosim.run(fmu_dir, duration=0.0, mode=3)
    tcp = np.array(rows[0][names.index("tcp_pos[1]"):names.index("tcp_pos[3]") + 1])
    push, (start, other) = _sideways_push(tasks, tcp, 3.0)
    assert (start, other) == (1, 2), "from hole2 toward hole3"
    path = tmp_path_factory.mktemp("push") / "push.csv"
    with open(path, "w") as f:
        f.write("t,fx,fy,fz,tx,ty,tz\n")
        for t, w in push:
            f.write(",".join(repr(float(x)) for x in [t] + w) + "\n")
    return path


def test_fmpy_loop_reproduces_the_native_closed_loop_in_path_switch(fmu_dir, fmpy_cosim, native_cosim, push_csv):
    secs = 3.0
    q0 = fmpy_cosim.DEFAULT_Q0
    names, rows = fmpy_cosim.run(fmu_dir, duration=secs, mode=3, wrench=str(push_csv), q0=q0)
    fmu = np.array(rows, dtype=np.float64)
    nat_names, native = native_cosim("--mode", "3", "--duration", repr(secs), "--wrench", str(push_csv),
                                     "--q0", ",".join(repr(x) for x in q0))
    assert names == nat_names
    assert fmu.shape == native.shape == (3001, len(names))
    tcp = [names.index(n) for n in names if n.startswith("tcp_pos")]
    dev = np.abs(fmu - native)
    max_tcp, max_all = dev[:, tcp].max(), dev.max()
    col = lambda n: native[:, names.index(n)]
    started = int(np.argmax(col("in_transition") > 0.5))
    moved = np.linalg.norm(native[-1, tcp] - native[0, tcp])
    print(f"fmpy loop vs native, Path Switch with a 60 N sideways push, {secs} s at 1 ms: "
          f"max |TCP_fmu - TCP_native| = {max_tcp:.3e} m, all columns {max_all:.3e}; "
          f"switch started at t = {col('time')[started]:.3f} s, TCP moved {moved:.3f} m")
    assert max_tcp <= 1e-9, f"TCP deviates by {max_tcp} m"
    assert fmu.tobytes() == native.tobytes(), f"not bit-identical (max deviation {max_all})"
    # The push really started a switch from hole2 toward hole3.
    assert col("active_path")[1] == 2
    assert 0.5 < col("time")[started] < 1.5, "the push starts a transition"
    assert col("belief[3]")[started] > 0.8


def test_fmpy_loop_fed_the_recorded_wrench_reproduces_the_native_path_switch_scenario(fmu_dir, fmpy_cosim,
                                                                                   record_scenario, tmp_path):
    summary = record_scenario(tmp_path)  # the default: scenarios/path_switch_drilling.rhai
    setup, steps, native = fmpy_cosim.read_recording(tmp_path)
    assert len(steps) > 50_000 and {m for _, m, _ in steps} == {3}, "the whole experiment, Path Switch"
    peak = max(math.sqrt(sum(f * f for f in w[:3])) for w, _, _ in steps)
    assert peak > 30.0, f"the recorded wrench carries the pushes and the drilling ({peak} N)"
    r = fmpy_cosim.replay(fmu_dir, tmp_path)
    print(f"\n{summary.strip()}\nfmpy loop over the recorded wrench: {r['steps']} steps in {r['wall_s']:.1f} s "
          f"(real-time factor {r['steps'] * 1e-3 / r['wall_s']:.2f}); max |TCP_fmu - TCP_native| = "
          f"{r['max_pos_dev']:.3e} m at t = {r['worst_time']:.3f} s, quaternion {r['max_quat_dev']:.3e}")
    assert r["steps"] == len(steps)
    assert r["max_pos_dev"] <= 1e-9, f"TCP deviates by {r['max_pos_dev']} m at t = {r['worst_time']} s"
    assert r["max_pos_dev"] == 0.0 and r["max_quat_dev"] == 0.0, "the coupling is the cell's own: bit-identical"


def test_coupled_fmu_state_restores_bit_for_bit(fmu_dir, fmpy_cosim, push_csv):
    push = fmpy_cosim.WrenchSchedule.from_csv(push_csv)
    sim = fmpy_cosim.CoSimulation(fmu_dir, mode=3)

    def run(n):
        out = []
        for _ in range(n):
            sim.step(push.at(sim.time))
            out.append(sim.row())
        return np.array(out, dtype=np.float64)

    run(850)  # into the transition
    assert sim.row()[sim.columns().index("in_transition")] == 1.0
    states = [s.fmu.getFMUstate() for s in (sim.ctrl, sim.plant)]
    blobs = [s.fmu.serializeFMUstate(st) for s, st in zip((sim.ctrl, sim.plant), states)]
    k = sim.k
    first = run(200)
    for s, st in zip((sim.ctrl, sim.plant), states):
        s.fmu.setFMUstate(st)
    sim.k = k
    again = run(200)
    assert again.tobytes() == first.tobytes(), "fmi2SetFMUstate did not restore bit for bit"
    for s, b in zip((sim.ctrl, sim.plant), blobs):
        s.fmu.setFMUstate(s.fmu.deSerializeFMUstate(b))
    sim.k = k
    third = run(200)
    assert third.tobytes() == first.tobytes(), "deserialized state did not restore bit for bit"
    sim.close()


def test_bad_parameters_fail_initialization_with_a_reason(controller_fmu, init_errors):
    errors = init_errors(controller_fmu, {"preset": "turbo"})
    assert any("preset" in m and "turbo" in m for m in errors), errors
    errors = init_errors(controller_fmu, {"tasks": "missing.json"})
    assert any("missing.json" in m and "cannot read" in m for m in errors), errors
