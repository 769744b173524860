"""The pathsnap_cell FMU as fmpy sees it: valid, the contract's variables, the repository's
scenarios in its resources, and `simulate_fmu` of its default scenario for the default
experiment equal to the native run of the same scenario (the `native_cell_run` example), bit for
bit; a scenario shorter than the experiment ends with fmi2Discard, which fmpy handles."""

import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

REPO = Path(__file__).resolve().parents[2]
N_SLOTS = 8
DT = 1e-3


def test_validate_fmu_finds_no_problems(cell_fmu):
    problems = validate_fmu(cell_fmu)
    assert problems == [], "\n".join(problems)


def test_model_description_contract(cell_fmu):
    md = read_model_description(cell_fmu)
    assert md.coSimulation.modelIdentifier == "pathsnap_cell"
    assert not md.coSimulation.canGetAndSetFMUstate and not md.coSimulation.canSerializeFMUstate
    by_name = {v.name: v for v in md.modelVariables}
    vec = lambda n, k: [f"{n}[{i}]" for i in range(1, k + 1)]
    outputs = (vec("tcp_pos", 3) + vec("tcp_quat", 4) + ["active_path"] + vec("belief", N_SLOTS) + vec("mu", N_SLOTS)
               + vec("f_operator", 6) + vec("f_drill", 6) + vec("f_est", 6) + ["in_transition", "mode", "holes_drilled",
               "switch_count", "expectations_failed", "scenario_done"] + vec("q", 7))
    for name in outputs:
        assert name in by_name, name
        assert by_name[name].causality == "output", name
    for name, ty in [("scenario", "String"), ("set", "String"), ("seed", "Integer"), ("out_dir", "String")]:
        assert by_name[name].causality == "parameter" and by_name[name].type == ty, name
    assert by_name["scenario"].start == "" and by_name["out_dir"].start == ""
    assert by_name["active_path"].type == by_name["mode"].type == "Integer"
    assert by_name["scenario_done"].type == by_name["in_transition"].type == "Boolean"
    assert all(v.causality != "input" for v in md.modelVariables), "the scenario is the experiment: no inputs"
    for v in md.modelVariables:
        assert v.description, f"{v.name} has no description"
        if v.type == "Real":
            assert v.unit, f"{v.name} has no unit"
    assert all(u.dependencies == [] for u in md.outputs), "no direct feed-through"
    # The initial outputs (the scenario's first step) depend on how the scenario is run.
    assert len(md.initialUnknowns) == len(md.outputs)
    for u in md.initialUnknowns:
        assert sorted(d.name for d in u.dependencies) == ["scenario", "seed", "set"], u.variable.name
    e = md.defaultExperiment
    assert (float(e.startTime), float(e.stopTime), float(e.stepSize)) == (0.0, 61.0, 1e-3), \
        "the default experiment ends just inside the default scenario (61.08 s)"


def test_the_archive_bundles_the_repository_scenarios(cell_fmu):
    with zipfile.ZipFile(cell_fmu) as z:
        names = set(z.namelist())
        committed = sorted(REPO.glob("scenarios/*.rhai")) + sorted(REPO.glob("scenarios/regression/*.rhai")) \
            + sorted(REPO.glob("scenarios/tasks/*"))
        assert len(committed) > 10
        for path in committed:
            rel = path.relative_to(REPO).as_posix()
            assert f"resources/{rel}" in names, rel
            assert z.read(f"resources/{rel}") == path.read_bytes(), f"{rel} differs from the committed file"
        assert "resources/scenarios/sweep/snap_in_release.rhai" in names


def _compare(result, names, native, what):
    """Every fmpy sample against the native row of the same step, exactly."""
    steps = np.rint(result["time"] / DT).astype(int)
    assert np.allclose(steps * DT, result["time"], rtol=0, atol=1e-9), "samples on the 1 ms grid"
    by_step = {int(s): i for i, s in enumerate(native[:, names.index("step")])}
    rows = np.array([by_step[s] for s in steps])
    compared, worst = 0, 0.0
    for name in result.dtype.names:
        if name == "time":
            continue
        fmu = result[name].astype(np.float64)
        nat = native[rows, names.index(name)]
        dev = np.abs(fmu - nat)
        worst = max(worst, float(dev.max()))
        bad = np.nonzero(fmu != nat)[0]
        assert bad.size == 0, f"{what}: {name} differs first at t = {result['time'][bad[0]]} s: {fmu[bad[0]]!r} vs {nat[bad[0]]!r}"
        compared += 1
    return compared, len(steps)


def test_simulate_fmu_of_the_default_scenario_equals_the_native_run(cell_fmu, native_cell):
    # The default experiment (0..61 s) ends inside the scenario: no Discard, every step OK.
    result = simulate_fmu(cell_fmu)
    assert result["time"][-1] == pytest.approx(61.0, abs=1e-9)
    assert not result["scenario_done"][-1]
    # Past the scenario's end, fmpy stops at the Discard of the step after the last one.
    result = simulate_fmu(cell_fmu, stop_time=65.0)
    steps = np.rint(result["time"] / DT).astype(int)
    every = int(steps[1] - steps[0])
    names, native = native_cell("--every", str(every))  # the whole default scenario
    end = native[-1, names.index("time")]
    assert 61.0 < end < 61.5, f"the default scenario ends at {end} s"
    assert result["time"][-1] == pytest.approx(end, abs=1e-12), "fmpy stops at the scenario's end (Discard)"
    compared, samples = _compare(result, names, native, "default scenario")
    print(f"simulate_fmu(pathsnap_cell.fmu), default scenario to its end: {compared} outputs x {samples} samples "
          f"(every {every} ms) equal to the native run exactly; at the end ({end} s): holes "
          f"{result['holes_drilled'][-1]}, switches {result['switch_count'][-1]}")
    assert result["holes_drilled"][-1] == 3 and result["switch_count"][-1] == 2
    assert result["scenario_done"][-1] and result["expectations_failed"][-1] == 0


def test_a_shorter_scenario_ends_with_a_discard_fmpy_stops_at(cell_fmu, native_cell):
    scenario = "scenarios/regression/snap_in.rhai"
    result = simulate_fmu(cell_fmu, start_values={"scenario": scenario, "seed": 3}, output_interval=0.01)
    names, native = native_cell(str(REPO / scenario), "--seed", "3")
    end = native[-1, names.index("time")]
    assert result["time"][-1] == pytest.approx(end, abs=1e-12), "fmpy stops at the last successful time"
    _compare(result, names, native, "snap_in.rhai")
    assert result["scenario_done"][-1] and result["snap_count"][-1] == 1
    assert result["expectations_failed"][-1] == 0


def test_bad_parameters_fail_initialization_with_a_reason(cell_fmu, init_errors):
    errors = init_errors(cell_fmu, {"set": "snap.c_t=4;snap.d0_t=0.2"})
    assert any("snap.d0_t" in m and "4.20" in m for m in errors), errors
    errors = init_errors(cell_fmu, {"scenario": "scenarios/missing.rhai"})
    assert any("scenarios/missing.rhai" in m for m in errors), errors
