"""Run-time changes of the controller FMU's mode and preset from an fmpy master, between
communication points, while a hand-like force holds the drill away from the paths: every
change is one bumpless change (the commanded torque changes by at most 2 Nm per 1 ms step, in
either call order), and a combination that makes no sense is refused by the next fmi2DoStep
with the reason."""

import numpy as np
import pytest


def _pull(sim, target):
    """A hand holding the drill at ``target`` (300 N/m, at most 60 N), as the operator model."""
    tcp = np.array(sim.tcp()[:3])
    f = 300.0 * (np.asarray(target) - tcp)
    n = np.linalg.norm(f)
    if n > 60.0:
        f *= 60.0 / n
    return [float(f[0]), float(f[1]), float(f[2]), 0.0, 0.0, 0.0]


def _run(fmpy_cosim, fmu_dir, change, before=1.5, after=5.0):
    sim = fmpy_cosim.CoSimulation(fmu_dir, mode=1, preset="snap_in")
    try:
        start = np.array(sim.tcp()[:3])
        target = start + np.array([0.05, 0.12, 0.10])  # 16 cm from the paths
        taus = []
        for _ in range(int(before / fmpy_cosim.DT)):
            sim.step(_pull(sim, start + min(1.0, sim.time / 1.0) * (target - start)))
            taus.append(sim.ctrl.get("tau", 7))
        change(sim)
        k0 = len(taus)
        entered = False
        for _ in range(int(after / fmpy_cosim.DT)):
            sim.step(_pull(sim, target))
            taus.append(sim.ctrl.get("tau", 7))
            entered |= bool(sim.ctrl.fmu.getBoolean(sim.ctrl.vrs("in_transition"))[0])
        steps = np.abs(np.diff(np.array(taus), axis=0)).max(axis=1)
        mode = sim.ctrl.fmu.getInteger(sim.ctrl.vrs("mode"))[0]
        return steps[:k0 - 1].max(), steps[k0 - 1:].max(), (mode, entered)
    finally:
        sim.close()


@pytest.mark.parametrize("order", ["mode_first", "preset_first"])
def test_entering_the_path_switch_from_snap_in_away_from_the_paths_is_bumpless(fmpy_cosim, fmu_dir, order):
    def change(sim):
        c, vrs = sim.ctrl.fmu, sim.ctrl.vrs
        if order == "mode_first":
            c.setInteger(vrs("mode"), [3])
            c.setString(vrs("preset"), ["path_switch"])
        else:
            c.setString(vrs("preset"), ["path_switch"])
            c.setInteger(vrs("mode"), [3])
        sim.mode = 3

    before, after, (mode, entered) = _run(fmpy_cosim, fmu_dir, change)
    # Was 318-320 Nm in one step before the entry transition and the hand-over blend.
    assert before <= 2.0, before
    assert after <= 2.0, f"largest per-step torque change after the change: {after:.3f} Nm"
    assert mode == 3 and entered, "the Path Switch runs and entered its path with a transition"


_REFUSAL = """
import sys
from fmpy.fmi1 import FMICallException
sys.path.insert(0, sys.argv[2])
import fmpy_cosim
sim = fmpy_cosim.CoSimulation(sys.argv[1], mode=1, preset="snap_in")
for _ in range(10):
    sim.step([0.0] * 6)
c, vrs = sim.ctrl.fmu, sim.ctrl.vrs
# Path Switch with the teach-in parameters: no translational path impedance.
c.setString(vrs("preset"), ["teach_in"])
c.setInteger(vrs("mode"), [3])
try:
    c.doStep(currentCommunicationPoint=sim.time, communicationStepSize=fmpy_cosim.DT)
    print("NOT REFUSED")
except FMICallException:
    print("REFUSED", c.getInteger(vrs("mode")), c.getString(vrs("preset")))
c.reset()
c.freeInstance()
sim.plant.close()
"""


def test_a_meaningless_combination_is_refused_by_the_next_step(fmu_dir):
    # In a process of its own: fmpy's logger proxy is one global, which an earlier test's
    # freed instance can leave dangling, and an fmi2Error message is always forwarded.
    import subprocess
    import sys
    from pathlib import Path

    examples = Path(__file__).resolve().parents[2] / "examples"
    out = subprocess.run([sys.executable, "-c", _REFUSAL, str(fmu_dir), str(examples)], capture_output=True,
                         text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    text = out.stdout
    assert "REFUSED [1]" in text, text
    assert "snap_in" in text.split("REFUSED")[1], "nothing was applied: " + text
    assert "refused, nothing changed" in text and "Path Switch" in text and "teach_in" in text, text
