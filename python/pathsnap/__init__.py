"""pathsnap: Path Snap-In / Path Switch co-simulation of the KUKA LBR iiwa 14 R820 from Python.

No Rust toolchain is needed: the wheel carries the simulation (the same code as the ``pathsnap``
command line), the repository's scenarios and the three FMI 2.0 Co-Simulation FMUs.

    >>> import pathsnap
    >>> r = pathsnap.run("path_switch_drilling")            # a bundled scenario, by name
    >>> r.summary["switches"], r.summary["holes_drilled"]
    >>> q = r.signals["/robot/joints"]["q"]                  # numpy array, shape (steps, 7)
    >>> m = pathsnap.model([0, 0.5, 0, -1, 0, 1, 0])          # tcp_pos, jacobian, mass_matrix, ...
    >>> from fmpy import simulate_fmu
    >>> simulate_fmu(pathsnap.fmu_path("cell"))

Conventions (docs/interfaces.md of the repository): SI units, base frame, radians; vectors
``[linear; angular]``, wrenches ``[force; torque]``, quaternions ``(w, x, y, z)``.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any, Dict, Iterable, Mapping, Optional, Sequence, Union

import numpy as np

from . import _pathsnap

__version__ = _pathsnap.__version__

__all__ = [
    "run",
    "Run",
    "ScenarioError",
    "read_mcap",
    "model",
    "fmu_path",
    "scenario_path",
    "scenarios",
    "record_replay",
]

_HERE = Path(__file__).resolve().parent
_SCENARIOS = _HERE / "scenarios"
_FMUS = _HERE / "fmus"
_FMU_NAMES = ("plant", "controller", "cell")


class ScenarioError(Exception):
    """A scenario could not run, or its run ended with an error (a script error, a limit).

    ``run`` is the partial :class:`Run` (its summary and recording cover the run up to the
    error) or ``None`` when nothing ran (a syntax error, an invalid ``set``)."""

    def __init__(self, message: str, run: "Optional[Run]" = None):
        super().__init__(message)
        self.run = run


def scenarios() -> list:
    """The names of the bundled scenarios (``"path_switch_drilling"``, ``"regression/switch"``, ...)."""
    return sorted(p.relative_to(_SCENARIOS).with_suffix("").as_posix() for p in _SCENARIOS.rglob("*.rhai"))


def scenario_path(scenario: Union[str, os.PathLike]) -> Path:
    """The file of a scenario: an existing path as given, else a bundled scenario by name, with or
    without ``.rhai`` and ``scenarios/`` (``"path_switch_drilling"``, ``"regression/switch"``)."""
    p = Path(scenario)
    if p.is_file():
        return p.resolve()
    name = p.as_posix()
    if name.startswith("scenarios/"):
        name = name[len("scenarios/"):]
    if not name.endswith(".rhai"):
        name += ".rhai"
    bundled = _SCENARIOS / name
    if bundled.is_file():
        return bundled
    raise FileNotFoundError(
        f"no scenario {str(scenario)!r}: not a file, and not a bundled scenario "
        f"(bundled: {', '.join(scenarios())})"
    )


def _set_text(name: str, value: Any) -> str:
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, (int, float, np.integer, np.floating)):
        if isinstance(value, (float, np.floating)) and not math.isfinite(value):
            raise ValueError(f"set[{name!r}] = {value}: not a finite number")
        text = repr(float(value)) if isinstance(value, (float, np.floating)) else str(int(value))
    elif isinstance(value, str):
        text = value
    elif value is None:
        text = "null"
    else:
        text = json.dumps(np.asarray(value).tolist() if isinstance(value, np.ndarray) else value)
    return f"{name}={text}"


class Run:
    """One run of a scenario.

    ``summary``: the run's ``summary.json`` as a dict. ``signals``: the recording's channels,
    read on first use, ``{topic: {field: numpy array}}`` with one row per recorded step
    (``signals["/robot/joints"]["q"]`` has shape ``(steps, 7)``; every channel also has ``t``
    and ``log_time``). ``exit_code`` as ``pathsnap run``: 0 every expectation held, 1 one failed,
    2 an error or a limit, 130 interrupted. ``out_dir`` holds ``run.mcap`` and ``summary.json``
    (a temporary directory, removed with the object, unless ``out_dir`` was given)."""

    def __init__(self, summary: dict, mcap: Optional[str], error: Optional[str], exit_code: int,
                 out_dir: Path, tmp: Optional[tempfile.TemporaryDirectory] = None):
        self.summary = summary
        self.mcap = Path(mcap) if mcap else None
        self.error = error
        self.exit_code = exit_code
        self.out_dir = out_dir
        self._tmp = tmp
        self._signals: Optional[Dict[str, Dict[str, Any]]] = None

    @property
    def ok(self) -> bool:
        """Every expectation held and nothing failed."""
        return self.exit_code == 0

    @property
    def signals(self) -> Dict[str, Dict[str, Any]]:
        if self._signals is None:
            if self.mcap is None:
                raise ValueError("this run has no recording (record=False)")
            self._signals = read_mcap(self.mcap)
        return self._signals

    def __repr__(self) -> str:
        s = self.summary
        return (f"<pathsnap.Run {s.get('scenario')!r}: {s.get('outcome')}, {s.get('sim_time_s', 0):.2f} s, "
                f"{s.get('steps')} steps, expectations {s['expectations']['passed']} passed / "
                f"{s['expectations']['failed']} failed>")


def run(scenario: Union[str, os.PathLike], set: Optional[Mapping[str, Any]] = None, seed: int = 0,
        out_dir: Optional[Union[str, os.PathLike]] = None, record: bool = True, record_every: int = 1,
        max_sim_time: Optional[float] = None, max_wall_time: Optional[float] = None) -> Run:
    """Runs a scenario as ``pathsnap run`` does and returns its :class:`Run`.

    ``scenario``: a ``.rhai`` file or a bundled scenario's name (:func:`scenarios`). ``set``:
    settings and script variables, as ``--set`` (``{"switch.b_th": 0.7, "push_force": 60,
    "plant_inertia": "drake_menagerie", "tau_ext_feedback": True}``). ``seed``: as ``--seed``.
    ``out_dir``: where ``run.mcap`` and ``summary.json`` go (default: a temporary directory).
    ``record_every``: record every n-th step. ``max_sim_time`` / ``max_wall_time``: limits [s]
    (default 3600 s simulated, no wall-time limit).

    A failed expectation does not raise (``run.ok`` is False, ``run.summary["expectations"]``
    lists it); an invalid script or setting, a script error and a reached limit raise
    :class:`ScenarioError` (with the partial run as ``.run`` when something ran)."""
    path = scenario_path(scenario)
    if isinstance(seed, bool) or int(seed) != seed or seed < 0:
        raise ValueError(f"seed = {seed!r}: expected an integer >= 0")
    if not (isinstance(record_every, int) and 1 <= record_every <= 1000):
        raise ValueError(f"record_every = {record_every!r}: expected an integer in 1 ..= 1000")
    overrides = [_set_text(str(k), v) for k, v in (set or {}).items()]
    tmp = None
    if out_dir is None:
        tmp = tempfile.TemporaryDirectory(prefix="pathsnap_run_")
        out = Path(tmp.name)
    else:
        out = Path(out_dir)
    try:
        summary, mcap, error, code = _pathsnap.run_scenario(
            str(path), overrides, int(seed), str(out), record, record_every, max_sim_time, max_wall_time)
    except ValueError as e:
        raise ScenarioError(str(e)) from None
    r = Run(json.loads(summary), mcap, error, code, out, tmp)
    if error is not None:
        raise ScenarioError(error, r)
    return r


def _array(kind: str, payload: Any, shape: Sequence[int], n: int) -> Any:
    if kind == "f64":
        return np.frombuffer(payload, dtype="<f8").reshape((n, *shape)).copy()
    if kind == "bool":
        return np.frombuffer(payload, dtype=np.uint8).reshape((n, *shape)).astype(bool)
    if kind == "str":
        return np.array(payload, dtype=object)
    return [json.loads(x) for x in payload]


def read_mcap(path: Union[str, os.PathLike]) -> Dict[str, Dict[str, Any]]:
    """The JSON channels of a recording as ``{topic: {field: column}}``, one row per message.

    Numbers become float64 arrays of shape ``(messages, *field shape)`` (``null`` = NaN, e.g.
    an absent active path), flags bool arrays, strings object arrays, and anything else (the
    Foxglove scene entities, ragged lists) a list of Python objects. Every channel has
    ``log_time`` [s]. A recording cut short (a crash, a full disk) is read up to where it
    ends, with a warning."""
    channels, truncated = _pathsnap.read_mcap(str(path))
    if truncated:
        import warnings
        warnings.warn(truncated, stacklevel=2)
    out = {}
    for topic, fields in channels.items():
        n = len(np.frombuffer(fields["log_time"][1], dtype="<f8"))
        out[topic] = {name: _array(kind, payload, shape, n) for name, (kind, payload, shape) in fields.items()}
    return out


def model(q: Iterable[float], dq: Optional[Iterable[float]] = None, ddq: Optional[Iterable[float]] = None,
          inertia: str = "lbrstack_cad", tool: str = "drill") -> Dict[str, Any]:
    """The robot model at one state, as ``pathsnap model --json``: ``tcp_pos``, ``tcp_quat``
    (w, x, y, z), ``jacobian`` (6x7, rows [linear; angular], base frame, at the TCP),
    ``mass_matrix``, ``coriolis_matrix`` (Mdot = C + C^T), ``gravity``, ``tau_rnea`` (M ddq +
    C dq + g), ``tcp_twist``, ``jdot_qdot``, energies and more; vectors and matrices as numpy
    arrays. ``dq`` and ``ddq`` default to zero; ``inertia``: ``lbrstack_cad`` or
    ``drake_menagerie``; ``tool``: ``drill`` (TCP at the drill tip) or ``none`` (the flange)."""
    def vec(name, v):
        a = np.zeros(7) if v is None else np.asarray(v, dtype=float).reshape(-1)
        if a.shape != (7,):
            raise ValueError(f"{name}: expected 7 numbers, got shape {np.shape(v)}")
        return [float(x) for x in a]
    doc = json.loads(_pathsnap.model_json(vec("q", q), vec("dq", dq), vec("ddq", ddq), inertia, tool))
    return {k: (np.asarray(v, dtype=float) if isinstance(v, list) else v) for k, v in doc.items()}


def fmu_path(name: str) -> str:
    """The path of a bundled FMU for fmpy or any FMI 2.0 master: ``"plant"``, ``"controller"`` or
    ``"cell"`` (``pathsnap_plant.fmu``, ...)."""
    if name not in _FMU_NAMES:
        raise ValueError(f"fmu_path({name!r}): expected one of {', '.join(_FMU_NAMES)}")
    p = _FMUS / f"pathsnap_{name}.fmu"
    if not p.is_file():
        raise FileNotFoundError(f"{p}: this installation of pathsnap carries no FMUs (built without scripts/wheel.sh?)")
    return str(p)


def record_replay(out_dir: Union[str, os.PathLike], scenario: Union[str, os.PathLike] = "path_switch_drilling",
                  set: Optional[Mapping[str, Any]] = None, seed: int = 0) -> int:
    """Runs ``scenario`` natively and writes what the plant and controller FMUs need to replay
    it (``setup.json``, ``wrench.csv``, ``tcp.csv``) into ``out_dir``, for
    ``examples/fmpy_cosim.py --replay``; returns the number of steps."""
    Path(out_dir).mkdir(parents=True, exist_ok=True)
    overrides = ";".join(_set_text(str(k), v) for k, v in (set or {}).items())
    return _pathsnap.record_replay(str(scenario_path(scenario)), overrides, int(seed), str(out_dir))
