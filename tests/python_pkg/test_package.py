"""The installed `pathsnap` wheel, as a Python user gets it (scripts/python_pkg_tests.sh runs this
in a fresh venv, from outside the source tree): runs, recordings as numpy arrays, the model,
the bundled FMUs in fmpy. Independent references: the `pathsnap` command line of the same
repository (PATHSNAP_BIN) and the published summary schema (docs/summary.schema.json)."""

import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import pathsnap

REPO = Path(os.environ["PATHSNAP_REPO"])
CLI = os.environ.get("PATHSNAP_BIN") or None


def test_the_package_is_the_installed_wheel_not_the_source_tree():
    here = Path(pathsnap.__file__).resolve()
    assert "site-packages" in here.parts, here
    source = (REPO / "python").resolve()
    assert source not in here.parents, f"imported from the source tree: {here}"
    assert (here.parent / "_pathsnap.abi3.so").is_file()
    assert pathsnap.__version__


def _validate(summary):
    import jsonschema
    schema = json.loads((REPO / "docs/summary.schema.json").read_text())
    jsonschema.validate(summary, schema)


def test_the_default_path_switch_experiment_by_name():
    r = pathsnap.run("path_switch_drilling")
    s = r.summary
    _validate(s)
    assert r.ok and s["outcome"] == "ok" and s["expectations"]["failed"] == 0
    assert s["holes_drilled"] == 3 and len(s["switches"]) == 2
    assert 61.0 < s["sim_time_s"] < 62.0
    joints = r.signals["/robot/joints"]
    steps = s["steps"]
    assert joints["q"].shape == (steps, 7) and joints["q"].dtype == np.float64
    assert joints["tau_cmd"].shape == (steps, 7)
    assert joints["torque_saturated"].dtype == bool
    tcp = r.signals["/robot/tcp"]
    assert tcp["pos"].shape == (steps, 3) and tcp["quat"].shape == (steps, 4)
    # Unit quaternions (f32 precision in the recording) and 1 ms steps.
    assert np.allclose(np.linalg.norm(tcp["quat"], axis=1), 1.0, atol=1e-6)
    assert np.allclose(np.diff(joints["t"]), 1e-3, atol=1e-6)
    # The largest per-step torque change from the recorded command agrees with the summary's
    # (the first step, from rest, excluded; f32 rounding of the recording).
    step = np.abs(np.diff(joints["tau_cmd"], axis=0))[1:].max()
    assert step == pytest.approx(s["max_torque_step_nm"], abs=1e-3)
    # Path Switch: the beliefs of the three paths sum to one at every step.
    beliefs = r.signals["/controller/switch"]["beliefs"]
    assert beliefs.shape == (steps, 3)
    assert np.allclose(beliefs.sum(axis=1), 1.0, atol=1e-5)
    modes = r.signals["/controller/state"]["mode"]
    assert set(modes) == {"path_switch"}
    assert "path_switch_drilling" in pathsnap.scenarios()


@pytest.mark.skipif(CLI is None, reason="PATHSNAP_BIN not given")
def test_a_run_with_settings_and_seed_equals_the_command_line(tmp_path):
    sets = {"switch.b_th": 0.7, "operator.tremor_std": 0.5}
    r = pathsnap.run("regression/switch", set=sets, seed=3, out_dir=tmp_path / "py")
    cli = subprocess.run(
        [CLI, "run", str(REPO / "scenarios/regression/switch.rhai"), "--out", str(tmp_path / "cli"), "--seed", "3",
         "--no-plots", "--set", "switch.b_th=0.7", "--set", "operator.tremor_std=0.5"],
        capture_output=True, text=True)
    assert cli.returncode == 0, cli.stderr
    want = json.loads((tmp_path / "cli/summary.json").read_text())
    got = r.summary
    assert (tmp_path / "py/summary.json").is_file() and (tmp_path / "py/run.mcap").is_file()
    for key in ("seed", "steps", "holes_drilled", "outcome"):
        assert got[key] == want[key], key
    # The same code in another build profile: equal to rounding.
    for key in ("max_torque_step_nm", "max_operator_force_n", "sim_time_s"):
        assert got[key] == pytest.approx(want[key], rel=1e-9, abs=1e-12), key
    assert [(w["from"], w["to"], w["t0_s"]) for w in got["switches"]] == \
        [(w["from"], w["to"], w["t0_s"]) for w in want["switches"]]
    assert got["seed"] == 3 and len(got["switches"]) >= 1


def test_failures_and_errors(tmp_path):
    # A failed expectation is a result, not an exception.
    script = tmp_path / "expects.rhai"
    script.write_text("let d0 = variable(\"d0\", 0.04);\nrun(0.1);\nexpect(d0 < 0.05, \"d0 is small\");\n")
    assert pathsnap.run(script).ok
    r = pathsnap.run(script, set={"d0": 0.08})
    assert r.exit_code == 1 and not r.ok and r.summary["expectations"]["failed"] == 1
    assert "expects.rhai:3:1" in r.summary["expectations"]["messages"][0]
    # Invalid settings and unknown scenarios raise with the reason.
    with pytest.raises(pathsnap.ScenarioError, match="plant_inertia=foo.*drake_menagerie"):
        pathsnap.run("regression/snap_in", set={"plant_inertia": "foo"})
    with pytest.raises(FileNotFoundError, match="path_switch_drilling"):
        pathsnap.run("no_such_scenario")
    with pytest.raises(ValueError, match="seed"):
        pathsnap.run("regression/snap_in", seed=-1)


def test_a_script_error_and_a_limit_raise_with_the_partial_run(tmp_path):
    script = tmp_path / "loop.rhai"
    script.write_text("loop {\n    run(0.001);\n}\n")
    with pytest.raises(pathsnap.ScenarioError, match=r"loop.rhai:2:5.*simulated-time limit of 0.2 s") as e:
        pathsnap.run(script, max_sim_time=0.2)
    part = e.value.run
    assert part is not None and part.summary["outcome"] == "error"
    _validate(part.summary)
    assert part.signals["/robot/joints"]["q"].shape == (part.summary["steps"], 7)
    bad = tmp_path / "bad.rhai"
    bad.write_text("mode(\"snapin\");\n")
    with pytest.raises(pathsnap.ScenarioError, match=r"bad.rhai:1:1.*unknown mode") as e:
        pathsnap.run(bad)
    assert e.value.run is None


def test_read_mcap_of_a_cut_recording_reads_up_to_the_cut(tmp_path):
    r = pathsnap.run("regression/snap_in", out_dir=tmp_path)
    full = pathsnap.read_mcap(r.mcap)["/robot/joints"]["q"]
    cut = tmp_path / "cut.mcap"
    data = r.mcap.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        part = pathsnap.read_mcap(cut)["/robot/joints"]["q"]
    assert any("ends early" in str(x.message) for x in w)
    assert 0 < len(part) < len(full)
    assert np.array_equal(part, full[: len(part)])


def test_model_equals_the_command_line():
    q = [0.1, 0.5, -0.2, -1.0, 0.3, 1.0, 0.2]
    dq = [0.2, -0.1, 0.3, 0.1, -0.2, 0.4, 0.1]
    ddq = [1.0, 0.5, -0.3, 0.2, 0.1, -0.4, 0.3]
    m = pathsnap.model(q, dq, ddq)
    assert m["jacobian"].shape == (6, 7) and m["mass_matrix"].shape == (7, 7)
    # Inverse dynamics is M ddq + C dq + g (an identity between the returned terms).
    tau = m["mass_matrix"] @ np.array(ddq) + m["coriolis_matrix"] @ np.array(dq) + m["gravity"]
    assert np.allclose(tau, m["tau_rnea"], atol=1e-9)
    # The TCP twist is J dq.
    assert np.allclose(m["jacobian"] @ np.array(dq), m["tcp_twist"], atol=1e-12)
    flange = pathsnap.model(np.zeros(7), tool="none")
    assert flange["tcp_pos"][2] == pytest.approx(1.332, abs=1e-9)
    with pytest.raises(ValueError, match="expected 7"):
        pathsnap.model([0.0] * 6)
    if CLI:
        out = subprocess.run([CLI, "model", "--q", ",".join(map(repr, q)), "--dq", ",".join(map(repr, dq)),
                              "--ddq", ",".join(map(repr, ddq)), "--json"], capture_output=True, text=True, check=True)
        doc = json.loads(out.stdout)
        for key in ("tcp_pos", "tcp_quat", "jacobian", "mass_matrix", "coriolis_matrix", "gravity", "tau_rnea"):
            assert np.array_equal(np.asarray(doc[key]), m[key]), key


def test_each_bundled_fmu_loads_and_validates_in_fmpy(tmp_path):
    from fmpy import read_model_description, simulate_fmu
    from fmpy.validation import validate_fmu

    for name in ("plant", "controller", "cell"):
        path = pathsnap.fmu_path(name)
        assert Path(path).stat().st_size <= 5_000_000
        problems = validate_fmu(path)
        assert problems == [], (name, problems)
        md = read_model_description(path)
        assert md.coSimulation.modelIdentifier == f"pathsnap_{name}"
    plant = simulate_fmu(pathsnap.fmu_path("plant"), stop_time=0.05, output_interval=1e-3)
    assert len(plant) == 51 and np.isfinite(plant["q[2]"]).all()
    cell = simulate_fmu(pathsnap.fmu_path("cell"), stop_time=0.5, output_interval=0.01,
                        start_values={"scenario": "scenarios/regression/snap_in.rhai"})
    assert cell["time"][-1] == pytest.approx(0.5) and not cell["scenario_done"][-1]
    with pytest.raises(ValueError, match="plant, controller, cell"):
        pathsnap.fmu_path("robot")


def test_record_replay_writes_what_the_fmu_pair_replays(tmp_path):
    steps = pathsnap.record_replay(tmp_path, "regression/snap_in")
    setup = json.loads((tmp_path / "setup.json").read_text())
    assert steps > 1000 and setup
    rows = (tmp_path / "wrench.csv").read_text().splitlines()
    assert len(rows) == steps + 1  # a header and one row per step


def _example(name):
    import importlib.util
    spec = importlib.util.spec_from_file_location(name, REPO / "examples" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_cosim_example_runs_on_the_bundled_fmus_with_the_shipped_push():
    cosim = _example("fmpy_cosim")
    fmu_dir = cosim._default_fmu_dir()
    assert Path(fmu_dir) == Path(pathsnap.fmu_path("plant")).parent
    # The usage example of the docstring: the 60 N push from path 2 toward path 3 switches.
    names, rows = cosim.run(fmu_dir, duration=3.0, mode=3, wrench=str(REPO / "examples/push_hole2_to_hole3.csv"))
    active = [r[names.index("active_path")] for r in rows]
    transition = [r[names.index("in_transition")] for r in rows]
    t = [r[names.index("time")] for r in rows]
    assert active[10] == 2, "starts on path 2 (4 cm before hole 2)"
    # The push (ramped up from 0.5 s, held from 0.7 s to 2 s) starts a transition (toward
    # path 3; it takes several seconds, longer than this run).
    start = next(k for k, x in enumerate(transition) if x)
    assert 0.5 < t[start] < 2.2, t[start]
    assert active[start] == 0 and all(transition[start:]), "in the transition to the end of the run"


def test_the_cosim_example_records_and_replays_a_scenario_without_cargo(tmp_path):
    cosim = _example("fmpy_cosim")
    code = cosim.main(["--record", str(tmp_path), "--replay", str(tmp_path)])
    assert code == 0, "the FMU pair reproduces the native TCP to 1e-9 m"
