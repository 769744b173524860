#!/usr/bin/env python3
"""Parameter sweep over the pathsnap cell FMU with fmpy on a dask cluster.

fmpy's parameter-variation pattern (one ``fmpy.simulate_fmu`` per parameter combination,
``start_values`` per task, the tasks spread over a ``dask.distributed`` cluster) applied to
``pathsnap_cell.fmu`` (written by ``pathsnap fmu --out DIR``). The default scenario is the
bundled ``scenarios/sweep/snap_in_release.rhai``: the operator guides the drill to ``offset``
metres beside drilling path 1, holds it there and lets go at t = 6 s; whether and how the Path
Snap-In pulls the drill onto the path depends on the release point and on the weight (4.5),
``mu_t = 0.5`` at ``d = snap.d0_t`` with slope ``snap.c_t``. The sweep varies

* ``snap.c_t`` (``--c-t``) and ``snap.d0_t`` (``--d0-t``; the safety bound (4.20) of the
  Snap-In preset requires ``d0_t < f_h,t / k_t = 80 N / 500 N/m = 0.16 m``; the FMU rejects
  larger values at initialization), both controller settings, and
* the operator's release offset (``--offset``, the scenario's ``variable("offset", ...)``),

each task passing ``start_values={'scenario': ..., 'set': 'snap.c_t=..;snap.d0_t=..;offset=..',
'seed': ...}`` exactly as ``pathsnap run --set``. Per task the result table has: ``snapped``
(``mu[1] > 0.95`` at the end), ``snap_count``, ``t_release`` (the end of the operator's last
non-zero force), ``t_snap_rel`` (first ``mu[1] > 0.95`` relative to the release; negative: the
drill snapped in while still held, NaN: never), ``d_release`` (distance from the path at the
release), ``max_attraction`` (largest Snap-In attraction ``mu_t |K_t e_t|`` toward path 1),
``final_distance``, ``end_time`` (the scenario's end: the FMU discards further steps) and the
task's wall time.

Usage::

    pathsnap fmu --out out/fmu
    python3 examples/fmpy_sweep.py --fmu out/fmu/pathsnap_cell.fmu --csv sweep.csv
    python3 examples/fmpy_sweep.py --csv sweep.csv      # with the pathsnap package: its cell FMU
    python3 examples/fmpy_sweep.py --fmu out/fmu/pathsnap_cell.fmu --workers 4 \\
        --c-t 2.5,5 --d0-t 0.03,0.04,0.06,0.1 --offset 0.04,0.08,0.12
    # on a running cluster (`dask scheduler` + `dask worker ADDRESS` with fmpy and numpy):
    python3 examples/fmpy_sweep.py --fmu out/fmu/pathsnap_cell.fmu --scheduler tcp://host:8786

By default a ``LocalCluster`` (``--workers`` processes, one thread each) is started on this
machine; ``--scheduler ADDRESS`` uses a running cluster instead. The FMU's bytes are scattered
to every worker, and unpacked once per machine (shared by its worker processes), so the workers need no shared file
system. Requires ``fmpy``, ``numpy`` and ``dask[distributed]`` (pinned in
``tests/python/requirements.txt``: ``pip install -r tests/python/requirements.txt``); importable (``grid``,
``run_sweep``, ``simulate``, ``Task``).
"""

import argparse
import csv
import hashlib
import math
import os
import shutil
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

SCENARIO = "scenarios/sweep/snap_in_release.rhai"
"""The bundled Snap-In release scenario (relative to the FMU's resources)."""

OUTPUTS = ["mu[1]", "distance[1]", "attraction[1]", "snap_count", "f_operator[1]", "f_operator[2]",
           "f_operator[3]", "scenario_done", "expectations_failed"]
"""The cell FMU outputs each task records."""

SNAPPED = 0.95
"""A path's weight above this is snapped in (the summary's criterion)."""

COLUMNS = ["c_t", "d0_t", "offset", "seed", "snapped", "snap_count", "t_release", "t_snap_rel", "d_release",
           "max_attraction", "final_distance", "end_time", "wall_s"]


@dataclass(frozen=True)
class Task:
    """One parameter combination."""

    c_t: float
    d0_t: float
    offset: float
    seed: int = 0

    def set_string(self) -> str:
        """The cell FMU's ``set`` parameter for this task."""
        return f"snap.c_t={self.c_t!r};snap.d0_t={self.d0_t!r};offset={self.offset!r}"


def grid(c_t, d0_t, offsets, seed=0):
    """Every combination of the slopes, thresholds and offsets (in that nesting order)."""
    return [Task(float(c), float(d), float(o), int(seed)) for c in c_t for d in d0_t for o in offsets]


def fmu_blob(path) -> tuple:
    """An FMU's ``(file name, bytes, sha256)``, shipped to the workers (scattered once, unpacked
    once per machine). Plain builtins, so that the workers need not import this module."""
    path = Path(path)
    data = path.read_bytes()
    return path.name, data, hashlib.sha256(data).hexdigest()


def _unpacked(blob: tuple, root=None) -> str:
    """The FMU unpacked on this machine (once per FMU content, shared by the worker processes),
    under ``root`` (default: the system's temporary directory; the unpacked copy stays there
    for later sweeps of the same FMU).

    The directory is never rewritten once complete (a loaded shared library must not change
    under a running simulation): a process unpacks into a private directory and renames it into
    place; if another process was first, its copy is used. The check is on disk, not in a
    module-level cache, because dask may ship this function by value (with fresh globals)."""
    from fmpy import extract

    name, data, sha = blob
    root = Path(root or tempfile.gettempdir()) / f"pathsnap-sweep-{sha[:16]}"
    done = root / "unpacked"
    if (done / "modelDescription.xml").is_file():
        return str(done)
    root.mkdir(parents=True, exist_ok=True)
    private = Path(tempfile.mkdtemp(prefix="part-", dir=root))
    fmu = private / name
    fmu.write_bytes(data)
    extract(str(fmu), unzipdir=str(private / "unpacked"))
    try:
        os.rename(private / "unpacked", done)
    except OSError:
        pass  # another process was first (or is); its copy is complete once renamed
    shutil.rmtree(private, ignore_errors=True)
    if not (done / "modelDescription.xml").is_file():
        raise RuntimeError(f"unpacking {name} into {done} failed")
    return str(done)


def analyse(task: Task, res, wall_s: float) -> dict:
    """The result row of one simulation (``res``: fmpy's structured result array)."""
    t = res["time"]
    mu = res["mu[1]"]
    f_op = np.sqrt(res["f_operator[1]"] ** 2 + res["f_operator[2]"] ** 2 + res["f_operator[3]"] ** 2)
    held = np.nonzero(f_op > 0.0)[0]
    # The operator's last non-zero force acted during the step ending at t[held[-1]].
    i_release = int(held[-1]) if held.size else 0
    snapped_at = np.nonzero(mu > SNAPPED)[0]
    t_release = float(t[i_release])
    return {
        "c_t": task.c_t,
        "d0_t": task.d0_t,
        "offset": task.offset,
        "seed": task.seed,
        "snapped": bool(mu[-1] > SNAPPED),
        "snap_count": int(res["snap_count"][-1]),
        "t_release": t_release,
        "t_snap_rel": float(t[snapped_at[0]]) - t_release if snapped_at.size else math.nan,
        "d_release": float(res["distance[1]"][i_release]),
        "max_attraction": float(res["attraction[1]"].max()),
        "final_distance": float(res["distance[1]"][-1]),
        "end_time": float(t[-1]),
        "wall_s": wall_s,
    }


def simulate(blob: tuple, task, scenario: str = SCENARIO, stop_time=None, output_interval=1e-3,
             unpack_root=None) -> dict:
    """One task (a :class:`Task` or its ``asdict``): ``fmpy.simulate_fmu`` of the cell FMU with
    the task's start values (runs on a worker). Without ``stop_time`` the FMU's default
    experiment applies (60 s); the scenario ends earlier, the FMU then discards the next step
    and fmpy stops there."""
    from fmpy import simulate_fmu

    if isinstance(task, dict):
        task = Task(**task)
    started = time.perf_counter()
    res = simulate_fmu(
        _unpacked(blob, unpack_root),
        start_values={"scenario": scenario, "set": task.set_string(), "seed": task.seed},
        stop_time=stop_time,
        output_interval=output_interval,
        output=OUTPUTS,
    )
    return analyse(task, res, time.perf_counter() - started)


def run_sweep(tasks, fmu_path, scheduler=None, workers=2, scenario=SCENARIO, stop_time=None, unpack_root=None):
    """Runs every task on a dask cluster (a new ``LocalCluster`` with ``workers`` processes, or
    the running one at ``scheduler``); returns the result rows in task order. ``unpack_root``:
    where the workers unpack the FMU (a directory on the workers' machines; default their
    temporary directory)."""
    try:
        from dask.distributed import Client, LocalCluster
    except ModuleNotFoundError as e:
        raise ModuleNotFoundError(
            f"fmpy_sweep.py needs dask[distributed] ({e}); install the pinned versions with "
            "`pip install -r tests/python/requirements.txt` (in this repository) or "
            "`pip install 'dask[distributed]'`") from e

    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None)
        client = Client(cluster)
    try:
        if __name__ != "__main__":
            # Imported (e.g. by the tests): the tasks refer to this module's functions by name,
            # so the workers get the module (run as a script, dask ships them by value).
            client.upload_file(__file__)
        blob = client.scatter(fmu_blob(fmu_path), broadcast=True)
        # Tasks as dicts (builtins travel without this module); pure=False: identical parameter
        # sets are simulated again, not deduplicated.
        futures = [client.submit(simulate, blob, asdict(task), scenario, stop_time, 1e-3, unpack_root, pure=False)
                   for task in tasks]
        return client.gather(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def write_csv(rows, file):
    """The result table as CSV (numbers in Python's shortest round-trip form)."""
    w = csv.DictWriter(file, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: repr(v) if isinstance(v, float) else v for k, v in r.items()})


def format_table(rows) -> str:
    """The result table for the terminal."""
    head = ["c_t", "d0_t [m]", "offset [m]", "seed", "snapped", "snaps", "t_rel [s]", "t_snap-t_rel [s]",
            "d_rel [mm]", "max attr [N]", "d_end [mm]", "end [s]", "wall [s]"]
    lines = [" ".join(f"{h:>10}" for h in head)]
    for r in rows:
        cells = [f"{r['c_t']:g}", f"{r['d0_t']:g}", f"{r['offset']:g}", str(r["seed"]), "yes" if r["snapped"] else "no",
                 str(r["snap_count"]), f"{r['t_release']:.3f}",
                 "never" if math.isnan(r["t_snap_rel"]) else f"{r['t_snap_rel']:+.3f}",
                 f"{1e3 * r['d_release']:.1f}", f"{r['max_attraction']:.2f}", f"{1e3 * r['final_distance']:.2f}",
                 f"{r['end_time']:.3f}", f"{r['wall_s']:.1f}"]
        lines.append(" ".join(f"{c:>10}" for c in cells))
    return "\n".join(lines)


def _floats(text: str):
    return [float(x) for x in text.split(",") if x.strip()]


def _default_fmu():
    """The installed pathsnap package's cell FMU, if there is one."""
    try:
        import pathsnap
        return pathsnap.fmu_path("cell")
    except (ModuleNotFoundError, FileNotFoundError):
        return None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fmu", default=_default_fmu(),
                   help="pathsnap_cell.fmu (from `pathsnap fmu --out DIR`; default: the installed pathsnap "
                        "package's)")
    p.add_argument("--scheduler", help="address of a running dask scheduler (default: a new LocalCluster)")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster worker processes (default 2)")
    p.add_argument("--c-t", type=_floats, default=[2.5, 5.0], help="snap.c_t values (default 2.5,5)")
    p.add_argument("--d0-t", type=_floats, default=[0.03, 0.04, 0.06, 0.1],
                   help="snap.d0_t values [m], each < 0.16 m (default 0.03,0.04,0.06,0.1)")
    p.add_argument("--offset", type=_floats, default=[0.04, 0.08, 0.12],
                   help="release offsets beside the path [m] (default 0.04,0.08,0.12)")
    p.add_argument("--seed", type=int, default=0, help="the runs' seed (default 0)")
    p.add_argument("--scenario", default=SCENARIO,
                   help=f"scenario in the FMU's resources, or an absolute path on the workers (default {SCENARIO}); "
                        "it must read the variable 'offset'")
    p.add_argument("--stop-time", type=float, help="stop time [s] (default: the FMU's, 60 s, or the scenario's end)")
    p.add_argument("--csv", help="write the result table to this CSV file")
    a = p.parse_args(argv)
    if a.fmu is None:
        p.error("--fmu is required (pathsnap_cell.fmu from `pathsnap fmu --out DIR`, or install the pathsnap "
                "package, which bundles it)")
    tasks = grid(a.c_t, a.d0_t, a.offset, a.seed)
    started = time.perf_counter()
    try:
        rows = run_sweep(tasks, a.fmu, scheduler=a.scheduler, workers=a.workers, scenario=a.scenario,
                         stop_time=a.stop_time)
    except ModuleNotFoundError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(format_table(rows))
    print(f"{len(rows)} simulations in {time.perf_counter() - started:.1f} s of wall time")
    if a.csv:
        with open(a.csv, "w", newline="") as f:
            write_csv(rows, f)
        print(f"wrote {a.csv}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
