"""The pathsnap_plant FMU as fmpy sees it: valid, same trajectory as the native plant,
exact FMU state save/restore."""

import shutil

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

DT = 1e-3
JOINTS = [f"q[{i}]" for i in range(1, 8)] + [f"dq[{i}]" for i in range(1, 8)]


def test_validate_fmu_finds_no_problems(plant_fmu):
    problems = validate_fmu(plant_fmu)
    assert problems == [], "\n".join(problems)


def test_model_description_contract(plant_fmu):
    md = read_model_description(plant_fmu)
    assert md.coSimulation.modelIdentifier == "pathsnap_plant"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    by_name = {v.name: v for v in md.modelVariables}
    expected = {
        "input": [f"tau[{i}]" for i in range(1, 8)] + [f"f_ext[{i}]" for i in range(1, 7)],
        "output": [f"{n}[{i}]" for n, k in [("q", 7), ("dq", 7), ("tcp_pos", 3), ("tcp_quat", 4), ("tau_ext", 7)]
                   for i in range(1, k + 1)],
        "parameter": [f"q0[{i}]" for i in range(1, 8)] + ["tool", "inertia_set", "integrator", "substeps"],
    }
    for causality, names in expected.items():
        for name in names:
            assert name in by_name, name
            assert by_name[name].causality == causality, name
    for v in md.modelVariables:
        assert v.description, f"{v.name} has no description"
        if v.type == "Real":
            assert v.unit, f"{v.name} has no unit"
    # Co-simulation plant: no output depends directly on an input.
    assert all(u.dependencies == [] for u in md.outputs)
    assert float(md.defaultExperiment.stepSize) == DT


def test_simulate_fmu_reproduces_the_native_plant(plant_fmu, native_run):
    stop = 2.0
    names, native = native_run(stop)
    result = simulate_fmu(
        plant_fmu,
        start_time=0.0,
        stop_time=stop,
        step_size=DT,
        output_interval=DT,
        output=names[1:],
    )
    assert len(result) == len(native) == 2001
    assert np.allclose(result["time"], native[:, 0], rtol=0, atol=1e-9)
    fmu = np.column_stack([result[n] for n in names[1:]])
    dev = np.abs(fmu - native[:, 1:])
    q_cols = [names[1:].index(n) for n in JOINTS[:7]]
    max_q, max_all = dev[:, q_cols].max(), dev.max()
    print(f"fmpy simulate_fmu vs native plant, tau = 0, 2 s at 1 ms: max |q_fmu - q_native| = {max_q:.3e}, all outputs {max_all:.3e}")
    assert max_q <= 1e-12
    assert max_all <= 1e-12
    # The arm really moved (not a trivially equal run at rest).
    assert np.abs(native[-1, 1:8] - native[0, 1:8]).max() > 0.1


def test_parameters_are_applied_and_bad_ones_rejected(plant_fmu, init_errors):
    flange = simulate_fmu(plant_fmu, stop_time=0.01, output_interval=DT, start_values={"tool": "none"},
                          output=["tcp_pos[3]"])
    drill = simulate_fmu(plant_fmu, stop_time=0.01, output_interval=DT, output=["tcp_pos[3]"])
    assert flange["tcp_pos[3]"][0] != drill["tcp_pos[3]"][0]
    errors = init_errors(plant_fmu, {"tool": "hammer"})
    assert any("'tool'" in m and "hammer" in m for m in errors), errors


class Slave:
    """A plant instance driven step by step through fmpy's FMU2Slave."""

    def __init__(self, path, name):
        self.md = read_model_description(path)
        self.dir = extract(path)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate()
        self.t = 0.0
        self.k = 0

    def initialize(self):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def vrs(self, names):
        return [self.vr[n] for n in names]

    def run(self, steps):
        """Steps with a time-varying torque and wrench; returns the outputs after each step."""
        rows = []
        for _ in range(steps):
            t = self.k * DT
            tau = [4.0 * np.sin(2 * np.pi * t + i) for i in range(7)]
            f_ext = [5.0, 0.0, -10.0 * t, 0.0, 0.3, 0.0]
            self.fmu.setReal(self.vrs([f"tau[{i}]" for i in range(1, 8)]), tau)
            self.fmu.setReal(self.vrs([f"f_ext[{i}]" for i in range(1, 7)]), f_ext)
            self.fmu.doStep(currentCommunicationPoint=self.k * DT, communicationStepSize=DT)
            self.k += 1
            names = JOINTS + [f"tau_ext[{i}]" for i in range(1, 8)] + [f"tcp_pos[{i}]" for i in range(1, 4)]
            rows.append(self.fmu.getReal(self.vrs(names)))
        return np.array(rows, dtype=np.float64)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)  # the unpacked FMU (fmpy leaves it)


def test_fmu_state_get_set_and_serialize_restore_bit_for_bit(plant_fmu):
    a = Slave(plant_fmu, "a")
    a.initialize()
    a.run(300)
    state = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(state)
    k_saved = a.k
    first = a.run(200)

    a.fmu.setFMUstate(state)
    a.k = k_saved
    again = a.run(200)
    assert again.tobytes() == first.tobytes(), "fmi2SetFMUstate did not restore bit for bit"

    restored = a.fmu.deSerializeFMUstate(blob)
    a.fmu.setFMUstate(restored)
    a.k = k_saved
    third = a.run(200)
    assert third.tobytes() == first.tobytes(), "deserialized state did not restore bit for bit"
    a.fmu.freeFMUstate(state)
    a.fmu.freeFMUstate(restored)
    a.close()

    # A second, only instantiated instance continues from the serialized state.
    b = Slave(plant_fmu, "b")
    b.fmu.setFMUstate(b.fmu.deSerializeFMUstate(blob))
    b.k = k_saved
    fresh = b.run(200)
    assert fresh.tobytes() == first.tobytes(), "state restored into another instance differs"
    b.close()
