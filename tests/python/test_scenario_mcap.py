"""A scenario that fails halfway leaves an MCAP that the `mcap` Python package reads to the
last step before the error (and `pathsnap run` exits 2 naming file:line:column)."""

import json
import subprocess
from pathlib import Path

from mcap.reader import make_reader

REPO = Path(__file__).resolve().parents[2]


def test_a_scenario_failing_halfway_leaves_a_readable_mcap(pathsnap_bin, tmp_path):
    script = REPO / "scripting" / "tests" / "data" / "fails_halfway.rhai"
    run = subprocess.run(
        [str(pathsnap_bin), "run", str(script), "--out", str(tmp_path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert run.returncode == 2, run.stdout + run.stderr
    assert "fails_halfway.rhai:5:1" in run.stderr and "switch.b_th" in run.stderr, run.stderr

    counts, last = {}, {}
    with open(tmp_path / "run.mcap", "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            last[channel.topic] = max(last.get(channel.topic, 0), message.log_time)
            if channel.message_encoding == "json":
                json.loads(message.data)
        stats = reader.get_summary().statistics
    print(f"read {sum(counts.values())} messages; /robot/joints: {counts['/robot/joints']}, last at {last['/robot/joints']} ns")
    assert stats.message_count == sum(counts.values())
    # One second at 1 ms: 1000 steps, the last one starting at 0.999 s, on every per-step channel.
    for topic in ["/robot/joints", "/robot/tcp", "/controller/state", "/controller/paths", "/controller/switch",
                  "/wrenches", "/operator", "/drill"]:
        assert counts[topic] == 1000, topic
        assert last[topic] == 999_000_000, topic
    assert counts["/tf"] == 100
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["outcome"] == "error" and summary["steps"] == 1000
