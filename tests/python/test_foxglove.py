"""``railcosim foxglove``: the Foxglove WebSocket live view of a running co-simulation, tested
with a plain ``websockets`` client speaking the Foxglove WebSocket protocol (subprotocol
``foxglove.sdk.v1``, what the SDK 0.30 server negotiates), as Foxglove itself would.

A default five-process run (embedded router, secure: the bridge joins with the run's
``access/monitor.json5``, read-only monitor rights) goes on in realtime; the bridge starts
while it runs. A first client joins: ``serverInfo``, then ``advertise`` of the four channels,
each with a JSON schema that parses; it subscribes to all of them and receives binary
message-data frames (opcode 1, subscription id, log time, JSON payload) whose ticks increase,
whose log time is the simulated time, and which match their schema's required fields; it
unsubscribes and no more arrive. It leaves, a second client joins the same server, gets the
later ticks, stays until the run ends and is told so by a status message; the bridge then
exits by itself, having rejected nothing.

The binary is ``$RAILCOSIM_BIN`` (default ``target/release/railcosim``).
"""

import asyncio
import json
import os
import socket
import struct
import subprocess
import tempfile
import time
from pathlib import Path

import pytest
from railcosim_bin import binary

websockets = pytest.importorskip("websockets")

REPO = Path(__file__).resolve().parents[2]
TOPICS = ["/carbody/acceleration", "/damper/force", "/controller/active", "/ride/indices"]
SUBPROTOCOL = "foxglove.sdk.v1"  # the Foxglove WebSocket protocol as the SDK 0.30 names it (inline schemas)
DURATION_S = 16


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_file(path: Path, proc: subprocess.Popen, timeout: float = 60.0) -> Path:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if path.exists() and path.stat().st_size > 0:
            return path
        assert proc.poll() is None, f"the run ended before {path} appeared: {proc.communicate()}"
        time.sleep(0.02)
    raise AssertionError(f"{path} did not appear within {timeout} s")


async def advertised(ws) -> dict:
    """Reads ``serverInfo`` and the ``advertise`` messages; returns the channels by topic."""
    first = json.loads(await asyncio.wait_for(ws.recv(), 10))
    assert first["op"] == "serverInfo", first
    channels = {}
    while sorted(channels) != sorted(TOPICS):
        op = json.loads(await asyncio.wait_for(ws.recv(), 10))
        if op["op"] == "advertise":
            channels.update({c["topic"]: c for c in op["channels"]})
    return channels


def data_frame(msg):
    """(subscription id, log time [ns], JSON payload) of a message-data frame, else None."""
    if not isinstance(msg, bytes) or msg[0] != 0x01:
        return None
    sid, log_time = struct.unpack_from("<IQ", msg, 1)
    return sid, log_time, json.loads(msg[13:])


async def collect(ws, subs: dict, until, timeout: float) -> dict:
    """Collects ``(log_time, payload)`` per topic until ``until(got)`` or ``timeout`` [s]."""
    got = {t: [] for t in subs.values()}
    end = time.monotonic() + timeout
    while not until(got) and time.monotonic() < end:
        try:
            frame = data_frame(await asyncio.wait_for(ws.recv(), max(0.05, end - time.monotonic())))
        except asyncio.TimeoutError:
            break
        if frame is not None:
            sid, log_time, payload = frame
            got[subs[sid]].append((log_time, payload))
    return got


async def first_client(url: str):
    async with websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None) as ws:
        assert ws.subprotocol == SUBPROTOCOL
        channels = await advertised(ws)
        subs = {i + 1: topic for i, topic in enumerate(TOPICS)}
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": sid, "channelId": channels[topic]["id"]} for sid, topic in subs.items()]}))
        got = await collect(ws, subs, lambda g: len(g["/ride/indices"]) >= 2, 20.0)
        await ws.send(json.dumps({"op": "unsubscribe", "subscriptionIds": list(subs)}))
        await asyncio.sleep(0.5)  # frames already on their way may still come
        while True:
            try:
                await asyncio.wait_for(ws.recv(), 0.05)
            except asyncio.TimeoutError:
                break
        after = await collect(ws, subs, lambda g: False, 1.0)
        return channels, got, after


async def second_client(url: str):
    """Joins again, takes some accelerations, then waits for the end-of-run status."""
    async with websockets.connect(url, subprotocols=[SUBPROTOCOL], max_size=None) as ws:
        channels = await advertised(ws)
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": 7, "channelId": channels["/carbody/acceleration"]["id"]}]}))
        got = await collect(ws, {7: "/carbody/acceleration"},
                            lambda g: len(g["/carbody/acceleration"]) >= 50, 10.0)
        await ws.send(json.dumps({"op": "unsubscribe", "subscriptionIds": [7]}))
        end = time.monotonic() + 60
        while time.monotonic() < end:
            msg = await asyncio.wait_for(ws.recv(), 60)
            if isinstance(msg, str) and json.loads(msg)["op"] == "status":
                return got["/carbody/acceleration"], json.loads(msg)
        return got["/carbody/acceleration"], None


def check_schema(channel: dict, payload: dict):
    assert channel["encoding"] == "json" and channel["schemaEncoding"] == "jsonschema", channel
    schema = json.loads(channel["schema"])
    assert schema["type"] == "object", channel
    for key in schema["required"]:
        assert key in payload and key in schema["properties"], (channel["topic"], key)


def increasing(seq) -> bool:
    return all(b > a for a, b in zip(seq, seq[1:]))


def test_foxglove_clients_join_a_running_launch_and_receive_increasing_ticks():
    out = Path(tempfile.mkdtemp(prefix="railcosim-pyfox-")) / "run"
    run_id = f"pyfox-{os.getpid()}"
    port = free_port()
    run = subprocess.Popen(
        [binary(), "launch", str(REPO / "launch" / "vehicle-mr.toml"), "--quiet",
         "--run-id", run_id, "--out", str(out),
         "--set", f"run.duration={DURATION_S}", "--set", "run.mode=realtime"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    bridge = None
    try:
        config = wait_file(out / "access" / "monitor.json5", run)
        bridge = subprocess.Popen(
            [binary(), "foxglove", "--config", str(config), "--run", run_id, "--port", str(port)],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        line = bridge.stderr.readline()
        assert f"ws://127.0.0.1:{port}" in line, line
        assert run.poll() is None, "the run ended before the client joined"
        url = f"ws://127.0.0.1:{port}"
        channels, got, after = asyncio.run(first_client(url))
        again, status = asyncio.run(second_client(url))
        stdout, stderr = run.communicate(timeout=120)
        assert run.returncode == 0, stderr
        bridge_err = bridge.stderr.read()
        assert bridge.wait(timeout=30) == 0, bridge_err
    finally:
        for p in (run, bridge):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait()

    assert sorted(channels) == sorted(TOPICS)
    for topic in TOPICS:
        assert got[topic], f"nothing on {topic}"
        check_schema(channels[topic], got[topic][0][1])
    assert not any(after.values()), "messages after unsubscribing"
    # Every 10th tick of the 1 kHz state and force, in order, log time = simulated time.
    for topic in ["/carbody/acceleration", "/damper/force"]:
        ticks = [m["tick"] for _, m in got[topic]]
        assert len(ticks) > 50 and increasing(ticks), topic
        assert all(t % 10 == 0 for t in ticks), topic
        assert all(abs(m["t"] - m["tick"] * 1e-3) < 1e-9 for _, m in got[topic]), topic
        assert all(abs(lt - m["t"] * 1e9) < 1e3 for lt, m in got[topic]), topic
    acc = [m for _, m in got["/carbody/acceleration"]]
    assert sorted(acc[0]["vertical"]) == ["cg", "front", "rear"]
    assert any(abs(m["vertical"]["front"]) > 1e-3 for m in acc), "a carbody at rest"
    force = [m for _, m in got["/damper/force"]]
    assert sorted(force[0]["force"]) == ["front_left", "front_right", "rear_left", "rear_right"]
    assert any(abs(f) > 1.0 for m in force for f in m["force"].values()), "no damper force"
    # A realtime run may fail safe when the host stalls the controller (docs/cosim-protocol.md
    # §6): the bridge forwards the damper's flag as it is, so every flagged tick lies in a
    # fail-safe interval of the recorder's summary, and an interval-free run flags none.
    intervals = json.loads((out / "summary.json").read_text())["failsafe"]
    flagged = [m["tick"] for m in force if m["failsafe"]]
    assert all(any(i["from_tick"] <= t <= i["to_tick"] for i in intervals) for t in flagged), \
        (flagged, intervals)
    # vehicle-mr.toml: the dampers obey the controller node throughout.
    active = [m for _, m in got["/controller/active"]]
    assert active and {m["active"] for m in active} == {force[0]["active"]}
    assert increasing([m["tick"] for m in active])
    windows = [m for _, m in got["/ride/indices"]]
    assert increasing([w["tick"] for w in windows])
    assert [p["point"] for p in windows[-1]["points"]] == ["cg", "front", "rear"]
    assert windows[-1]["points"][0]["rms_vertical"] > 0
    # The second client got later ticks, and the end of the run as a status.
    assert len(again) >= 50 and increasing([m["tick"] for _, m in again])
    assert again[0][1]["tick"] > acc[-1]["tick"]
    assert status is not None and "ended" in status["message"], status
    assert f"run {run_id} ended (final summary" in bridge_err, bridge_err
    assert bridge_err.count(" 0 rejected") == 4, bridge_err


def test_undecodable_samples_are_counted_and_logged_not_forwarded():
    """On an ``--insecure`` run (anyone may publish) an outsider puts garbage, a force record
    and malformed JSON on keys only the bridge listens to (``<run>/rogue/state``,
    ``<run>/rogue/force``, ``<run>/recorder/indices`` is the recorder's own: not touched);
    the bridge counts and logs each rejection, keeps serving and ends with the run."""
    zenoh = pytest.importorskip("zenoh")
    out = Path(tempfile.mkdtemp(prefix="railcosim-pyfox-bad-")) / "run"
    run_id = f"pyfoxbad-{os.getpid()}"
    run = subprocess.Popen(
        [binary(), "launch", str(REPO / "launch" / "vehicle-eq19.toml"), "--quiet", "--insecure",
         "--run-id", run_id, "--out", str(out),
         "--set", "run.duration=6", "--set", "run.mode=realtime"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    bridge = session = None
    try:
        endpoint = wait_file(out / "endpoint", run).read_text().split()[0]
        bridge = subprocess.Popen(
            [binary(), "foxglove", "--connect", endpoint, "--run", run_id, "--port", "0"],
            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        assert "serving run" in bridge.stderr.readline()
        c = zenoh.Config()
        c.insert_json5("mode", '"client"')
        c.insert_json5("connect/endpoints", json.dumps([endpoint]))
        c.insert_json5("scouting/multicast/enabled", "false")
        session = zenoh.open(c)
        force = struct.pack("<HHQ16s8d16sI", 1, 4, 10, b"rogue".ljust(16, b"\0"),
                            *([0.0] * 8), b"x".ljust(16, b"\0"), 0)
        # Put only once the bridge's subscription has reached this session: a put before
        # that is dropped by Zenoh (seen in CI: 1 of 3 state samples counted).
        state_pub = session.declare_publisher(f"railcosim/{run_id}/rogue/state")
        force_pub = session.declare_publisher(f"railcosim/{run_id}/rogue/force")
        deadline = time.monotonic() + 30
        while not (state_pub.matching_status.matching and force_pub.matching_status.matching):
            assert time.monotonic() < deadline, "the bridge's subscriptions never matched"
            time.sleep(0.05)
        # Apart by more than a tick: a realtime run's router without access control passes
        # at most 4 puts per tick from a session on a port (railcosim_launch::rate_limit).
        for payload in (b"garbage", b"", force):
            state_pub.put(payload)
            time.sleep(0.005)
        force_pub.put(b"\x01\x00\x04")
        stdout, stderr = run.communicate(timeout=120)
        assert run.returncode == 0, stderr
        err = bridge.stderr.read()
        assert bridge.wait(timeout=30) == 0, err
    finally:
        if session is not None:
            session.close()
        for p in (run, bridge):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait()
    assert "/carbody/acceleration sample rejected (1 so far)" in err, err
    assert "/damper/force sample rejected (1 so far)" in err, err
    assert "/carbody/acceleration 0 forwarded, 3 rejected" in err, err
    assert "/damper/force 0 forwarded, 1 rejected" in err, err
    assert f"run {run_id} ended (final summary" in err, err
