"""`pathsnap run --live` against a client written from the published Foxglove WebSocket protocol
(the ws-protocol spec of foxglove.websocket.v1, which the Foxglove SDK serves under the name
foxglove.sdk.v1): serverInfo and advertise as JSON text, a subscribe request, Message Data as
binary frames (opcode 0x01, u32 subscription id, u64 log time [ns], payload)."""

import asyncio
import json
import re
import signal
import struct
import subprocess
import time
from pathlib import Path

import pytest
import websockets
from mcap.reader import make_reader

# The SDK's name of the v1 protocol (the same messages as foxglove.websocket.v1); its v1.1
# (schemas in a table of their own) is not offered, so the advertisements carry the schemas.
SUBPROTOCOL = "foxglove.sdk.v1"

# A short run: the Path Switch from a start pose, nobody touching the robot, 1.5 s of robot time.
SCRIPT = """
mode("path_switch", "path_switch");
start_joints_deg([-27.4, 38.7, -1.9, -75.8, 1.3, 65.5, 5.5]);
run(1.5);
"""

# The channels the test subscribes to and the JSON fields their messages must have.
FIELDS = {
    "/setup": ["scenario", "seed", "path_names", "path_points", "panels"],
    "/robot/joints": ["t", "q", "dq", "tau_cmd", "tau_applied", "tau_ext"],
    "/controller/state": ["t", "mode", "mu", "in_transition", "kappa_pos"],
    "/tf": ["transforms"],
    "/scene/static": ["entities", "deletions"],
}
SCHEMA_NAMES = {"/tf": "foxglove.FrameTransforms", "/scene/static": "foxglove.SceneUpdate"}


def start_live(pathsnap_bin: Path, tmp_path: Path, *extra: str) -> tuple[subprocess.Popen, str]:
    """Starts `pathsnap run --live --port 0 --wait-for-client` and returns it with its URL once
    the run waits for a subscription (all channels advertised)."""
    script = tmp_path / "short.rhai"
    script.write_text(SCRIPT)
    proc = subprocess.Popen(
        [str(pathsnap_bin), "run", str(script), "--out", str(tmp_path / "out"), "--no-plots",
         "--live", "--port", "0", "--wait-for-client", *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    url = None
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        line = proc.stderr.readline()
        if not line:
            break
        m = re.search(r"live view: (ws://\S+)", line)
        if m:
            url = m.group(1)
        if url and "waiting for a client to subscribe" in line:
            return proc, url
    proc.kill()
    pytest.fail(f"no live-view URL on stderr: {proc.communicate()}")


async def receive(url: str, topics, stop_after=None, then=None):
    """Connects, subscribes to `topics` as they are advertised and collects
    topic -> [(log time, JSON, channel, arrival time)] until the server closes, or until `stop_after`
    messages, then calls `then()` and drops the connection without a closing handshake."""
    got = {}
    # Offering the old name too: the server picks the one it speaks.
    async with websockets.connect(url, subprotocols=["foxglove.websocket.v1", SUBPROTOCOL], max_size=None,
                                  close_timeout=0.2) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        channels, subs = {}, {}
        async for frame in ws:
            if isinstance(frame, str):
                msg = json.loads(frame)
                if msg["op"] == "advertise":
                    new = []
                    for ch in msg["channels"]:
                        channels[ch["id"]] = ch
                        if ch["topic"] in topics:
                            sub_id = len(subs) + 1
                            subs[sub_id] = ch
                            new.append({"id": sub_id, "channelId": ch["id"]})
                    if new:
                        await ws.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                continue
            assert frame[0] == 0x01, f"unexpected binary opcode {frame[0]}"
            sub_id, log_time = struct.unpack_from("<IQ", frame, 1)
            ch = subs[sub_id]
            got.setdefault(ch["topic"], []).append((log_time, json.loads(frame[13:]), ch, time.monotonic()))
            if stop_after and sum(len(v) for v in got.values()) >= stop_after:
                if then:
                    then()
                ws.transport.abort()
                break
    return got


def test_live_view_streams_the_recordings_channels_and_schemas(pathsnap_bin, tmp_path):
    proc, url = start_live(pathsnap_bin, tmp_path, "--speed", "0")
    try:
        got = asyncio.run(asyncio.wait_for(receive(url, set(FIELDS)), 120))
        out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 0, out + err
    print({k: len(v) for k, v in got.items()})
    assert set(got) == set(FIELDS), f"received {sorted(got)}"

    # The same channels, schemas and encodings as the recording.
    with open(tmp_path / "out" / "run.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    mcap_channels = {c.topic: (c, summary.schemas[c.schema_id]) for c in summary.channels.values()}
    for topic, msgs in got.items():
        ch = msgs[0][2]
        mc, ms = mcap_channels[topic]
        assert ch["encoding"] == mc.message_encoding == "json", topic
        assert ch["schemaEncoding"] == ms.encoding == "jsonschema", topic
        assert ch["schemaName"] == ms.name, topic
        assert json.loads(ch["schema"]) == json.loads(ms.data), topic
        if topic in SCHEMA_NAMES:
            assert ch["schemaName"] == SCHEMA_NAMES[topic]
        props = json.loads(ch["schema"]).get("properties", {})
        for field in FIELDS[topic]:
            assert field in props, f"{topic}: schema lacks {field}"
            assert all(field in m for _, m, _, _ in msgs), f"{topic}: a message lacks {field}"

    # Per-step messages: log time = simulation time, in order, 1 ms apart at the start (the
    # first 1024 messages fit the server's queue, so none of them is dropped).
    joints = got["/robot/joints"]
    for log_time, m, _, _ in joints:
        assert log_time == round(m["t"] * 1e9)
        assert len(m["q"]) == 7 and len(m["tau_ext"]) == 7
    times = [lt for lt, _, _, _ in joints]
    assert times == sorted(times)
    assert times[:20] == [i * 1_000_000 for i in range(20)]
    assert len(got["/tf"][0][1]["transforms"]) >= 9
    assert got["/setup"][0][0] == 0
    # The robot's geometry is in the static scene.
    ids = {e["id"] for e in got["/scene/static"][0][1]["entities"]}
    assert any(i.startswith("robot/") for i in ids), ids

    # Streaming changes nothing in the recording: the same bytes as a run without --live.
    plain = subprocess.run([str(pathsnap_bin), "run", str(tmp_path / "short.rhai"), "--out", str(tmp_path / "plain"),
                            "--no-plots"], capture_output=True, text=True, check=False)
    assert plain.returncode == 0, plain.stderr
    assert (tmp_path / "plain" / "run.mcap").read_bytes() == (tmp_path / "out" / "run.mcap").read_bytes()


def test_a_client_that_disconnects_does_not_stop_the_run(pathsnap_bin, tmp_path):
    proc, url = start_live(pathsnap_bin, tmp_path, "--speed", "0")
    try:
        got = asyncio.run(asyncio.wait_for(receive(url, {"/robot/joints"}, stop_after=50), 60))
        out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert len(got["/robot/joints"]) == 50
    assert proc.returncode == 0, out + err
    assert "panic" not in err, err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["outcome"] == "ok" and summary["steps"] == 1500, summary


def test_ctrl_c_during_a_live_run_still_writes_the_summary(pathsnap_bin, tmp_path):
    # Real time: the 1.5 s run takes 1.5 s of wall time; interrupt it after 0.3 s of data.
    proc, url = start_live(pathsnap_bin, tmp_path, "--speed", "1")
    try:
        got = asyncio.run(asyncio.wait_for(
            receive(url, {"/robot/joints"}, stop_after=300, then=lambda: proc.send_signal(signal.SIGINT)), 60))
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
    joints = got["/robot/joints"]
    assert len(joints) == 300
    # Paced at real time: 0.3 s of simulation took about as long to arrive (messages come in
    # batches of about 40 ms of simulation).
    sim_span = (joints[-1][0] - joints[0][0]) * 1e-9
    wall_span = joints[-1][3] - joints[0][3]
    assert sim_span > 0.25 and wall_span > sim_span - 0.1, (sim_span, wall_span)
    assert proc.returncode == 130, out + err
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["outcome"] == "interrupted", summary
    # Paced: the run was stopped well before its end.
    assert 300 <= summary["steps"] < 1500, summary["steps"]
