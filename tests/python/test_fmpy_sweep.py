"""examples/fmpy_sweep.py on a local dask cluster with two worker processes: a small grid over
the Snap-In threshold snap.d0_t and the release offset gives plausible results (the preset
snaps in from nearby, a larger d0_t snaps from farther, the attraction stays below the human
limit of (4.20)), and identical parameters give identical results."""

import math
import time


def test_a_small_sweep_on_a_local_dask_cluster(cell_fmu, fmpy_sweep, tmp_path):
    tasks = fmpy_sweep.grid(c_t=[2.5], d0_t=[0.04, 0.10], offsets=[0.06, 0.12])
    tasks.append(tasks[1])  # repeated (pure=False: simulated again): must give the same result
    started = time.perf_counter()
    rows = fmpy_sweep.run_sweep(tasks, cell_fmu, workers=2, unpack_root=str(tmp_path / "unpacked"))
    wall = time.perf_counter() - started
    print(f"\n{fmpy_sweep.format_table(rows)}\n{len(rows)} simulations on 2 dask workers in {wall:.1f} s")
    with open(tmp_path / "sweep.csv", "w", newline="") as f:
        fmpy_sweep.write_csv(rows, f)
    assert (tmp_path / "sweep.csv").read_text().splitlines()[0].startswith("c_t,d0_t,offset")
    r = {(x["d0_t"], x["offset"]): x for x in rows[:4]}
    for x in rows:
        assert x["end_time"] == 9.0, "the scenario ends at 9 s: the FMU discards the next step"
        # The operator lets go at 6 s; the hand's force fades over its grip change time
        # (operator.grip_change_time, 0.1 s), so the last non-zero force is just before 6.1 s.
        assert 6.0 < x["t_release"] <= 6.1 + 1e-9, "the operator lets go at 6 s, over 0.1 s"
        assert x["max_attraction"] < 80.0, "the attraction stays below f_h,t (4.20)"
    # The preset (d0_t = 4 cm, c_t = 2.5) snaps in from 6 cm, not from 12 cm.
    assert r[(0.04, 0.06)]["snapped"] and r[(0.04, 0.06)]["snap_count"] == 1
    assert not r[(0.04, 0.12)]["snapped"] and math.isnan(r[(0.04, 0.12)]["t_snap_rel"])
    assert r[(0.04, 0.12)]["final_distance"] > 0.1
    # A larger d0_t snaps from farther: from 12 cm, after the release.
    far = r[(0.10, 0.12)]
    assert far["snapped"] and far["t_snap_rel"] > 0.0 and far["max_attraction"] > 1.0
    # Identical parameters, identical results (timing aside).
    strip = lambda x: {k: repr(v) for k, v in x.items() if k != "wall_s"}  # repr: NaN == NaN
    assert strip(rows[4]) == strip(rows[1])


def test_without_dask_the_sweep_names_what_to_install(cell_fmu, tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[2] / "examples" / "fmpy_sweep.py"
    # dask made unimportable, as on a machine without it.
    code = ("import sys, runpy; sys.modules['dask'] = None; sys.modules['dask.distributed'] = None; "
            f"sys.argv = ['fmpy_sweep.py', '--fmu', {str(cell_fmu)!r}]; runpy.run_path({str(script)!r}, run_name='__main__')")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert "needs dask[distributed]" in r.stderr and "tests/python/requirements.txt" in r.stderr, r.stderr
    assert "Traceback" not in r.stderr, r.stderr
