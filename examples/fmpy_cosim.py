#!/usr/bin/env python3
"""Co-simulation of the pathsnap controller and plant FMUs with fmpy, in a plain loop.

Couples ``pathsnap_controller.fmu`` and ``pathsnap_plant.fmu`` (written by
``pathsnap fmu --out DIR``) through fmpy's ``FMU2Slave`` at a 1 ms communication step, the
FMUs' internal tick:

* before the first step the initial outputs are exchanged: the plant's ``q``, ``dq``,
  ``tau_ext`` go to the controller's inputs of the same names, the controller's ``tau`` to the
  plant's ``tau``;
* each step (Gauss-Seidel, controller first): the controller steps from ``t`` to ``t + h`` with
  the plant's outputs at ``t``; its new ``tau`` and the operator wrench of the step go to the
  plant's ``tau`` and ``f_ext``; the plant steps; its outputs go to the controller.

So the plant applies, during ``[t, t + h]``, the torque the controller computed from the plant's
state at ``t``: the native sampled loop (``cargo run -p pathsnap-fmus --example
native_cosim_run`` runs the same loop natively; the tests compare the two bit for bit).

The operator wrench is an optional CSV file with rows ``t,fx,fy,fz,tx,ty,tz`` (s, N, N.m, base
frame, at the TCP; a header line is allowed), each row held from its time on (zero before the
first row).

Usage (``examples/push_hole2_to_hole3.csv`` is a 60 N push from the start pose on path 2
sideways toward path 3, from 0.5 s to 2 s: it starts a Path Switch)::

    pathsnap fmu --out out/fmu
    python3 examples/fmpy_cosim.py --fmu-dir out/fmu --duration 3 --mode 3 \\
        --wrench examples/push_hole2_to_hole3.csv --out cosim.csv

With the Python package installed (``pip install dist/pathsnap-*.whl``, see the README),
``--fmu-dir`` defaults to the package's bundled FMUs, so no Rust toolchain is needed.

Replaying a scenario: ``python3 examples/fmpy_cosim.py --record DIR [--scenario NAME]`` (with the
Python package; without it: ``cargo run -p pathsnap-fmus --example record_scenario -- --out DIR
[SCENARIO.rhai]``) runs a scenario natively (default: the Path Switch drilling experiment) and
writes ``DIR/setup.json`` (how to configure the two FMUs like the scenario's cell: start
joints, inertia sets, tool, its paths as inline ``tasks`` JSON, its controller parameters as
inline ``preset`` JSON), ``DIR/wrench.csv`` (the operator + drill wrench at the TCP, the
controller ``mode`` and ``follow_path`` of every step) and ``DIR/tcp.csv`` (the native TCP
pose at every communication point). ``--replay DIR`` runs this loop over the recorded wrench
and compares the TCP with the native run at every step::

    python3 examples/fmpy_cosim.py --fmu-dir out/fmu --replay DIR
    python3 examples/fmpy_cosim.py --record DIR --replay DIR     # both, with the package

``--mode``: 0 gravity compensation, 1 Path Snap-In, 2 Orientation Snap, 3 Path Switch,
4 path following on ``--follow-path``. ``--preset auto`` (default) picks the thesis's preset
for the mode (teach_in for 2, path_switch for 3, snap_in otherwise). The robot starts at rest
at ``--q0`` (rad; default: the reference pose 4 cm before hole 2 of the drilling cell). The
output CSV has one row per step (t = 0 included): ``time``, the plant's ``tcp_pos[1..3]``,
``tcp_quat[1..4]`` and ``q[1..7]``, the controller's ``tau[1..7]``, ``active_path``,
``in_transition``, ``mu[1..n]`` and ``belief[1..n]`` (``n`` = number of task paths); numbers
in Python's shortest round-trip form.

Requires ``fmpy``; the ``pathsnap`` package is optional (bundled FMUs, ``--record``);
importable (``run``, ``replay``, ``CoSimulation``).
"""

import argparse
import bisect
import csv
import json
import math
import shutil
import sys
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

DT = 1e-3
"""Communication step = the FMUs' internal tick [s]."""

SCHEDULE_TOL = 1e-9
"""A wrench row applies from ``t_row - SCHEDULE_TOL`` on (as in the native runner)."""

# Joints 4 cm before hole 2 of the reference drilling cell [deg] (docs/cell.md).
HOLE2_JOINTS_DEG = [5.7, 10.8, 0.5, -71.3, -5.5, 53.2, 7.6]
DEFAULT_Q0 = [math.radians(x) for x in HOLE2_JOINTS_DEG]

THESIS_PRESETS = {2: "teach_in", 3: "path_switch"}
"""The thesis's preset per mode; others use snap_in."""


def thesis_preset(mode):
    return THESIS_PRESETS.get(mode, "snap_in")


class WrenchSchedule:
    """A piecewise-constant wrench: rows ``(t, [fx, fy, fz, tx, ty, tz])``, non-decreasing t."""

    def __init__(self, rows=()):
        self.times = [float(t) for t, _ in rows]
        self.values = [[float(x) for x in w] for _, w in rows]
        for i, w in enumerate(self.values):
            if len(w) != 6:
                raise ValueError(f"wrench row {i + 1}: {len(w)} values, expected 6")
        if any(b < a for a, b in zip(self.times, self.times[1:])):
            raise ValueError("wrench rows must have non-decreasing times")

    @classmethod
    def from_csv(cls, path):
        rows = []
        with open(path, newline="") as f:
            for n, line in enumerate(csv.reader(f)):
                if not line or not "".join(line).strip() or line[0].lstrip().startswith("#"):
                    continue
                try:
                    values = [float(x) for x in line]
                except ValueError:
                    if n == 0 and not rows:
                        continue  # header
                    raise ValueError(f"{path}: line {n + 1} is not numeric: {line}")
                if len(values) != 7:
                    raise ValueError(f"{path}: line {n + 1} has {len(values)} columns, expected 7")
                rows.append((values[0], values[1:]))
        return cls(rows)

    def at(self, t):
        """The wrench of the step starting at ``t``."""
        k = bisect.bisect_right(self.times, t + SCHEDULE_TOL)
        return self.values[k - 1] if k > 0 else [0.0] * 6


class Slave:
    """One FMU instance with value references by name."""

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

    def vrs(self, name, n=None):
        if n is None:
            return [self.vr[name]]
        return [self.vr[f"{name}[{i}]"] for i in range(1, n + 1)]

    def get(self, name, n):
        return self.fmu.getReal(self.vrs(name, n))

    def set(self, name, values):
        self.fmu.setReal(self.vrs(name, len(values)), list(values))

    def set_start(self, name, value):
        """Sets a scalar parameter or input of any type by name (before initialization)."""
        v = next((v for v in self.md.modelVariables if v.name == name), None)
        if v is None:
            raise KeyError(f"{self.md.coSimulation.modelIdentifier} has no variable {name!r}")
        vr = [v.valueReference]
        if v.type == "String":
            self.fmu.setString(vr, [str(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean(vr, [bool(value)])
        elif v.type in ("Integer", "Enumeration"):
            self.fmu.setInteger(vr, [int(value)])
        else:
            self.fmu.setReal(vr, [float(value)])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)  # the unpacked FMU (fmpy leaves it)


class CoSimulation:
    """The controller and plant FMUs coupled at 1 ms (see the module docs)."""

    def __init__(self, fmu_dir, mode=3, preset="auto", q0=None, follow_path=1, tasks=None, plant_settings=None,
                 controller_settings=None):
        """``plant_settings`` / ``controller_settings``: further start values by variable name
        (e.g. ``{"inertia_set": "drake_menagerie"}``, ``{"tau_ext_feedback": True}``)."""
        fmu_dir = Path(fmu_dir)
        self.plant = Slave(str(fmu_dir / "pathsnap_plant.fmu"), "plant")
        self.ctrl = Slave(str(fmu_dir / "pathsnap_controller.fmu"), "controller")
        q0 = DEFAULT_Q0 if q0 is None else [float(x) for x in q0]
        self.plant.set("q0", q0)
        c = self.ctrl.fmu
        c.setString(self.ctrl.vrs("preset"), [thesis_preset(mode) if preset == "auto" else preset])
        if tasks is not None:
            c.setString(self.ctrl.vrs("tasks"), [tasks])
        self.mode, self.follow_path = int(mode), int(follow_path)
        c.setInteger(self.ctrl.vrs("mode"), [self.mode])
        c.setInteger(self.ctrl.vrs("follow_path"), [self.follow_path])
        for slave, settings in ((self.plant, plant_settings), (self.ctrl, controller_settings)):
            for name, value in (settings or {}).items():
                slave.set_start(name, value)
        for s in (self.plant, self.ctrl):
            s.fmu.setupExperiment(startTime=0.0)
            s.fmu.enterInitializationMode()
            s.fmu.exitInitializationMode()
        self.n_paths = c.getInteger(self.ctrl.vrs("n_paths"))[0]
        self.k = 0
        # Value references of the exchanged signals, one FMI call per direction and step.
        exchanged = ("q", "dq", "tau_ext")
        self._measured_p = [vr for n in exchanged for vr in self.plant.vrs(n, 7)]
        self._measured_c = [vr for n in exchanged for vr in self.ctrl.vrs(n, 7)]
        self._tau_c = self.ctrl.vrs("tau", 7)
        self._plant_in = self.plant.vrs("tau", 7) + self.plant.vrs("f_ext", 6)
        self._tcp = self.plant.vrs("tcp_pos", 3) + self.plant.vrs("tcp_quat", 4)
        # The initial outputs: plant -> controller inputs, controller tau -> plant.
        self._plant_to_controller()
        self.plant.set("tau", self.ctrl.get("tau", 7))

    def _plant_to_controller(self):
        self.ctrl.fmu.setReal(self._measured_c, self.plant.fmu.getReal(self._measured_p))

    @property
    def time(self):
        return self.k * DT

    def set_mode(self, mode, follow_path=None):
        """Changes the controller's ``mode`` (and ``follow_path``) input from the next step on."""
        if follow_path is not None and int(follow_path) != self.follow_path:
            self.follow_path = int(follow_path)
            self.ctrl.fmu.setInteger(self.ctrl.vrs("follow_path"), [self.follow_path])
        if int(mode) != self.mode:
            self.mode = int(mode)
            self.ctrl.fmu.setInteger(self.ctrl.vrs("mode"), [self.mode])

    def tcp(self):
        """The plant's TCP pose: ``tcp_pos[1..3] + tcp_quat[1..4]``."""
        return self.plant.fmu.getReal(self._tcp)

    def step(self, wrench):
        """One communication step with ``wrench`` at the plant's TCP."""
        t = self.time
        self.ctrl.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=DT)
        self.plant.fmu.setReal(self._plant_in, self.ctrl.fmu.getReal(self._tau_c) + list(wrench))
        self.plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=DT)
        self._plant_to_controller()
        self.k += 1

    def columns(self):
        n = self.n_paths
        names = lambda p, k: [f"{p}[{i}]" for i in range(1, k + 1)]
        return (["time"] + names("tcp_pos", 3) + names("tcp_quat", 4) + names("q", 7) + names("tau", 7)
                + ["active_path", "in_transition"] + names("mu", n) + names("belief", n))

    def row(self):
        n = self.n_paths
        c = self.ctrl.fmu
        return ([self.time] + self.plant.get("tcp_pos", 3) + self.plant.get("tcp_quat", 4) + self.plant.get("q", 7)
                + self.ctrl.get("tau", 7)
                + [float(c.getInteger(self.ctrl.vrs("active_path"))[0]),
                   float(bool(c.getBoolean(self.ctrl.vrs("in_transition"))[0]))]
                + self.ctrl.get("mu", n) + self.ctrl.get("belief", n))

    def close(self):
        self.ctrl.close()
        self.plant.close()


def run(fmu_dir, duration=3.0, mode=3, wrench=None, preset="auto", q0=None, follow_path=1, tasks=None):
    """Runs the co-simulation; returns ``(column names, rows)``, one row per step, t = 0 included.

    ``wrench``: a ``WrenchSchedule``, a CSV path, or None (no wrench)."""
    if wrench is None:
        wrench = WrenchSchedule()
    elif not isinstance(wrench, WrenchSchedule):
        wrench = WrenchSchedule.from_csv(wrench)
    sim = CoSimulation(fmu_dir, mode=mode, preset=preset, q0=q0, follow_path=follow_path, tasks=tasks)
    try:
        rows = [sim.row()]
        for _ in range(int(round(duration / DT))):
            sim.step(wrench.at(sim.time))
            rows.append(sim.row())
        return sim.columns(), rows
    finally:
        sim.close()


def read_recording(recording_dir):
    """A recording of ``record_scenario``: ``(setup dict, steps, native TCP rows)``; ``steps``
    are ``(wrench, mode, follow_path)`` per step, the TCP rows ``[t, pos(3), quat(4)]`` per
    communication point (t = 0 included)."""
    d = Path(recording_dir)
    setup = json.loads((d / "setup.json").read_text())

    def rows(name, columns):
        with open(d / name, newline="") as f:
            r = csv.reader(f)
            header = next(r)
            if len(header) != columns:
                raise ValueError(f"{d / name}: {len(header)} columns, expected {columns}")
            return [[float(x) for x in line] for line in r if line]

    steps = [(row[1:7], int(row[7]), int(row[8])) for row in rows("wrench.csv", 9)]
    tcp = rows("tcp.csv", 8)
    if not len(steps) == setup["steps"] == len(tcp) - 1:
        raise ValueError(f"{d}: {len(steps)} wrench rows, {len(tcp)} TCP rows, setup says {setup['steps']} steps")
    return setup, steps, tcp


def replay(fmu_dir, recording_dir):
    """Replays a recorded scenario through the FMU pair (configured from ``setup.json``, fed
    the recorded wrench and mode of every step); returns a dict with ``steps``,
    ``max_pos_dev`` [m] and ``max_quat_dev`` (largest deviation from the native TCP over all
    communication points), ``worst_time`` [s] and ``wall_s``."""
    setup, steps, native = read_recording(recording_dir)
    sim = CoSimulation(fmu_dir, mode=setup["mode"], preset=setup["preset"], q0=setup["q0"],
                       follow_path=setup["follow_path"], tasks=setup["tasks"],
                       plant_settings={"inertia_set": setup["plant_inertia_set"], "tool": setup["tool"]},
                       controller_settings={"inertia_set": setup["controller_inertia_set"], "tool": setup["tool"],
                                            "tau_ext_feedback": setup["tau_ext_feedback"],
                                            "torque_saturation": setup["torque_saturation"]})
    started = time.perf_counter()
    worst_pos, worst_quat, worst_k = 0.0, 0.0, 0
    try:
        for k in range(len(steps) + 1):
            if k > 0:
                wrench, mode, follow_path = steps[k - 1]
                sim.set_mode(mode, follow_path)
                sim.step(wrench)
            tcp, ref = sim.tcp(), native[k][1:]
            # A NaN deviation counts as infinite (max() and > would pass it over).
            dev = [abs(a - b) if math.isfinite(a) else math.inf for a, b in zip(tcp, ref)]
            dp, dq = max(dev[:3]), max(dev[3:])
            if dp > worst_pos:
                worst_pos, worst_k = dp, k
            worst_quat = max(worst_quat, dq)
    finally:
        sim.close()
    return {"steps": len(steps), "max_pos_dev": worst_pos, "max_quat_dev": worst_quat, "worst_time": worst_k * DT,
            "wall_s": time.perf_counter() - started}


def write_csv(out, names, rows):
    out.write(",".join(names) + "\n")
    for r in rows:
        out.write(",".join(repr(float(x)) for x in r) + "\n")


def _default_fmu_dir():
    """The installed pathsnap package's FMUs, if there is one, else ``out/fmu``."""
    try:
        import pathsnap
        return str(Path(pathsnap.fmu_path("plant")).parent)
    except (ModuleNotFoundError, FileNotFoundError):
        return "out/fmu"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--fmu-dir", default=_default_fmu_dir(),
                   help="directory with pathsnap_controller.fmu and pathsnap_plant.fmu (default: the installed "
                        "pathsnap package's, else out/fmu)")
    p.add_argument("--duration", type=float, default=3.0, help="simulated time [s] (default 3)")
    p.add_argument("--mode", type=int, default=3, help="controller mode 0..4 (default 3, Path Switch)")
    p.add_argument("--follow-path", type=int, default=1, help="path of mode 4 (1-based)")
    p.add_argument("--preset", default="auto", help="teach_in, snap_in, path_switch, a .json file, or auto")
    p.add_argument("--tasks", default=None, help="the controller's tasks file (default: the bundled drilling cell)")
    p.add_argument("--q0", default=None, help="initial joints, 7 comma-separated values [rad]")
    p.add_argument("--wrench", default=None, help="CSV t,fx,fy,fz,tx,ty,tz of the operator wrench at the TCP")
    p.add_argument("--out", default="-", help="output CSV (default: stdout)")
    p.add_argument("--replay", default=None, metavar="DIR",
                   help="replay a recording of the record_scenario example and compare the TCP with it")
    p.add_argument("--record", default=None, metavar="DIR",
                   help="first record a scenario for --replay into DIR (needs the pathsnap package)")
    p.add_argument("--scenario", default="path_switch_drilling",
                   help="the scenario --record runs (a bundled name or a .rhai file; default path_switch_drilling)")
    a = p.parse_args(argv)
    if a.record is not None:
        try:
            import pathsnap
        except ModuleNotFoundError:
            p.error("--record needs the pathsnap package (pip install dist/pathsnap-*.whl; see the README), "
                    "or run: cargo run -p pathsnap-fmus --example record_scenario -- --out DIR")
        steps = pathsnap.record_replay(a.record, a.scenario)
        print(f"recorded {steps} steps of {a.scenario} into {a.record}")
        if a.replay is None:
            return 0
    if a.replay is not None:
        r = replay(a.fmu_dir, a.replay)
        print(f"{r['steps']} steps replayed in {r['wall_s']:.1f} s of wall time "
              f"(real-time factor {r['steps'] * DT / r['wall_s']:.2f}): max |TCP_fmu - TCP_native| = "
              f"{r['max_pos_dev']:.3e} m (t = {r['worst_time']:.3f} s), quaternion {r['max_quat_dev']:.3e}")
        return 0 if r["max_pos_dev"] <= 1e-9 else 1
    q0 = None if a.q0 is None else [float(x) for x in a.q0.split(",")]
    if q0 is not None and len(q0) != 7:
        p.error(f"--q0 needs 7 values, got {len(q0)}")
    names, rows = run(a.fmu_dir, duration=a.duration, mode=a.mode, wrench=a.wrench, preset=a.preset, q0=q0,
                      follow_path=a.follow_path, tasks=a.tasks)
    if a.out == "-":
        write_csv(sys.stdout, names, rows)
    else:
        with open(a.out, "w") as f:
            write_csv(f, names, rows)
        print(f"wrote {len(rows)} rows to {a.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
