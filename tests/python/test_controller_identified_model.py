"""The pathsnap_controller FMU with the identified model `pathsnap identify` writes
(parameter `identified_model`): at rest, in gravity compensation, its torque differs from the
nominal model's by the gravity torque of the parameter change the JSON says, computed here
independently from the flange pose (virtual work, finite differences over q)."""

import json
import subprocess

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

G = 9.81  # the model's gravity [m/s^2] (docs/interfaces.md: gravity along -z)
TOOL = ["tool.m", "tool.mx", "tool.my", "tool.mz"]


class Controller:
    """One controller FMU instance in gravity compensation (mode 0), stepped at rest."""

    def __init__(self, unzipdir, md, strings):
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c")
        self.fmu.instantiate()
        for name, value in strings.items():
            self.fmu.setString([self.vr[name]], [value])
        self.fmu.setInteger([self.vr["mode"]], [0])
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.t = 0.0

    def vrs(self, name, n):
        return [self.vr[f"{name}[{i}]"] for i in range(1, n + 1)]

    def step(self, q):
        self.fmu.setReal(self.vrs("q", 7), list(q))
        self.fmu.setReal(self.vrs("dq", 7), [0.0] * 7)
        self.fmu.doStep(self.t, 1e-3)
        self.t += 1e-3

    def tau(self, q):
        self.step(q)
        return np.array(self.fmu.getReal(self.vrs("tau", 7)))

    def pose(self, q):
        """TCP position and rotation matrix of the controller's model at q."""
        self.step(q)
        p = np.array(self.fmu.getReal(self.vrs("tcp_pos", 3)))
        w, x, y, z = self.fmu.getReal(self.vrs("tcp_quat", 4))
        r = np.array([
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ])
        return p, r

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()


def identify(pathsnap_bin, out, *sets):
    args = [str(pathsnap_bin), "identify", "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    subprocess.run(args, check=True, capture_output=True, text=True)
    return json.loads(out.read_text())


def params(doc, names):
    by = dict(zip(doc["base_names"], doc["base_params"]))
    return np.array([by[n] for n in names])


@pytest.fixture(scope="module")
def unpacked(controller_fmu, tmp_path_factory):
    d = tmp_path_factory.mktemp("ctrl_identified")
    return extract(controller_fmu, unzipdir=str(d / "fmu")), read_model_description(controller_fmu)


def test_identified_model_changes_the_gravity_torque_by_what_the_json_says(unpacked, pathsnap_bin, tmp_path):
    unzipdir, md = unpacked
    # The drill is 25 % heavier than the controller's model says; the joint torque sensors
    # have the cell's 0.1 Nm noise.
    heavy_file = tmp_path / "heavy.json"
    heavy = identify(pathsnap_bin, heavy_file, "plant.tool_mass_error=0.25")
    # The nominal cell without sensor noise: its identification is the nominal model's base
    # parameters (checked below against the FMU without identified model).
    nominal_file = tmp_path / "nominal.json"
    nominal = identify(pathsnap_bin, nominal_file, "plant.sensor_noise.tau_std=0")
    assert "report" in heavy and heavy["base_names"] == nominal["base_names"]
    print(f"\nidentified drill mass {heavy['tool_mass']:.4f} kg (nominal identification "
          f"{nominal['tool_mass']:.4f} kg), cog {heavy['tool_cog']} m")
    assert heavy["tool_mass"] / nominal["tool_mass"] == pytest.approx(1.25, rel=0.01)

    with_heavy = Controller(unzipdir, md, {"identified_model": str(heavy_file)})
    with_nominal_id = Controller(unzipdir, md, {"identified_model": nominal_file.read_text()})
    plain = Controller(unzipdir, md, {})
    flange = Controller(unzipdir, md, {"tool": "none"})  # TCP = flange

    # The tool block of the base parameters lumps everything that moves with the flange: its
    # mass at the flange origin and its first moment in the flange frame. Its potential energy
    # is U = g (m z_flange + (R_flange h)_z), and its gravity torques dU/dq.
    d_tool = params(heavy, TOOL) - params(nominal, TOOL)
    links = [n for n in heavy["base_names"] if n not in TOOL]
    d_links = params(heavy, links) - params(nominal, links)
    # The link parameters differ only by the sensor noise; each enters a torque with a
    # coefficient of at most g (a first moment's column is R^T (z_j x g)).
    tol = G * np.abs(d_links).sum() + 1e-6

    def u_tool(q):
        p, r = flange.pose(q)
        return G * (d_tool[0] * p[2] + r[2] @ d_tool[1:])

    q0 = np.radians([5.7, 10.8, 0.5, -71.3, -5.5, 53.2, 7.6])
    poses = [q0 + np.array(dq) for dq in [
        [0.0] * 7,
        [0.3, -0.4, 0.5, 0.3, -0.6, -0.5, 1.0],
        [-0.5, 0.3, -0.4, 0.6, 0.8, 0.4, -1.2],
        [1.0, 0.5, 0.2, 0.5, 0.3, -0.8, 0.5],
    ]]
    h = 1e-6
    worst, largest, nominal_gap = 0.0, 0.0, 0.0
    for q in poses:
        tau_plain = plain.tau(q)
        nominal_gap = max(nominal_gap, np.abs(with_nominal_id.tau(q) - tau_plain).max())
        change = with_heavy.tau(q) - tau_plain
        predicted = np.array([(u_tool(q + h * e) - u_tool(q - h * e)) / (2 * h) for e in np.eye(7)])
        worst = max(worst, np.abs(change - predicted).max())
        largest = max(largest, np.abs(change).max())
    print(f"gravity torque change {largest:.3f} Nm, vs the JSON's prediction {worst:.2e} Nm "
          f"(bound {tol:.2e} Nm); nominal identification vs nominal model {nominal_gap:.2e} Nm")
    # Without noise the identification is the nominal model (to the fit's rounding).
    assert nominal_gap < 1e-6
    assert largest > 1.0, "0.49 kg more at the flange changes the gravity torque by Newton metres"
    assert worst < tol
    for c in (with_heavy, with_nominal_id, plain, flange):
        c.close()


def test_a_wrong_identified_model_fails_initialization_with_a_reason(controller_fmu, init_errors):
    bad = json.dumps({"format": "pathsnap-identified-model/1", "tool_mass": 2.0, "tool_cog": [0, 0, 0.1],
                      "base_names": ["tool.m"], "base_params": [2.0]})
    errors = init_errors(controller_fmu, {"identified_model": bad})
    assert any("identified_model" in m and "base_names" in m for m in errors), errors
