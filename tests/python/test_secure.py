"""Secure by default, tried with the real Python client (``eclipse-zenoh`` 1.10.2), as an outsider
on the same machine would (issue 17).

A default ``railcosim launch`` (embedded router, no flag) admits only the run's own nodes, which
get per-run random credentials on their stdin, and the identities the launch file's ``[access]``
names, whose Zenoh client configs are in ``<run>/access/<id>.json5`` (0600, removed at the end).
The router's ACL is derived from the graph: each node publishes its own outputs only, monitors
only read, admin queries come from ``[access] admins`` only.

- ``test_default_run_refuses_the_attacks``: no credentials and a wrong password cannot connect;
  with the ``monitor`` credentials (read-only) spoofed commands in the controller's name with
  out-of-range values, NaN, garbage, truncated payloads, a flood from a sender ``rogue`` and an
  admin request are all refused by the router: a second monitor session receives none of them,
  no node counts a rejection, no swap, and the time series is byte-identical to the same run
  without the attacker.
- ``test_insecure_reproduces_todays_result``: with ``--insecure`` and the inputs on Zenoh
  (``run.data_plane=zenoh``) the same attacker joins without credentials and its spoofed
  commands are applied (the trace differs, commands are clamped); the damper still refuses
  commands whose header names a sender other than the node of their key
  (``command:sender-key-mismatch``).
- ``test_insecure_on_the_plane_hears_no_attacker``: the same ``--insecure`` run on the
  shared-memory plane (the default of a local lockstep run): the router passes the spoofs on,
  no node hears them, the trace is the in-process one.
- ``test_python_controller_and_operator_with_credentials``: the skyhook controller example joins a
  default run as the foreign controller ``pyctl`` and an ``operator`` (admin) swaps it in live;
  the ``monitor`` identity's admin request gets no answer.
- ``test_python_monitor_with_credentials``: the monitor example watches a default run with the
  ``monitor`` credentials.

The binary is ``$RAILCOSIM_BIN`` (default target/release/railcosim).
"""

import csv
import importlib.util
import json
import math
import os
import struct
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import pytest
import zenoh

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("RAILCOSIM_BIN", str(ROOT / "target" / "release" / "railcosim"))
LAUNCH = ROOT / "launch" / "quarter-bump-mr.toml"
CONTROLLER = ROOT / "examples" / "python" / "skyhook_controller.py"
MONITOR = ROOT / "examples" / "python" / "monitor.py"
ATTACK_S = 6.0

HEADER = struct.Struct("<HHQ16s")
COMMAND = struct.Struct("<4d")


def command(tick, sender, values, schema=1):
    return HEADER.pack(schema, 3, tick, sender.encode().ljust(16, b"\0")) + COMMAND.pack(*values)


def binary():
    if not Path(BIN).exists():
        pytest.fail(f"railcosim binary not found at {BIN}: build it or set RAILCOSIM_BIN")
    return BIN


def wait_file(path, proc, timeout=60.0):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if path.exists() and path.stat().st_size > 0:
            return path
        if proc.poll() is not None:
            raise AssertionError(f"the run ended before {path} appeared: {proc.communicate()}")
        time.sleep(0.02)
    raise AssertionError(f"{path} did not appear within {timeout} s")


def launch(out, run_id, *extra, file=LAUNCH, duration=ATTACK_S):
    return subprocess.Popen(
        [binary(), "launch", str(file), "--run-id", run_id, "--set", f"run.duration={duration}",
         "--json", "--quiet", "--out", str(out), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(proc, timeout=300):
    stdout, stderr = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, stdout + stderr
    return json.loads(stdout), stderr


def client(endpoint, user=None, password=None):
    c = zenoh.Config()
    c.insert_json5("mode", '"client"')
    c.insert_json5("connect/endpoints", json.dumps([endpoint]))
    c.insert_json5("scouting/multicast/enabled", "false")
    if user is not None:
        c.insert_json5("transport/auth/usrpwd/user", json.dumps(user))
        c.insert_json5("transport/auth/usrpwd/password", json.dumps(password))
    return zenoh.open(c)


def refused(endpoint, user=None, password=None):
    try:
        s = client(endpoint, user, password)
    except Exception:
        return True
    s.close()
    return False


class Attacker:
    """Publishes every attack of issue 17 on one session until stopped, stamped for the ticks
    just ahead of the plant state it hears (when it may subscribe) or of a tick counter."""

    SPOOFS = ([1e308, -1e308, 7.0, -3.0], [math.nan, 0.5, 0.5, 0.5], [math.inf, 0, 0, 0])

    def __init__(self, session, run_id, admin=True):
        self.s, self.root, self.admin = session, f"railcosim/{run_id}", admin
        self.tick, self.sent, self.admin_replies = 0, 0, 0
        self.stop = threading.Event()
        self.sub = session.declare_subscriber(f"{self.root}/plant/state", self.on_state)
        self.thread = threading.Thread(target=self.loop, daemon=True)
        self.thread.start()

    def on_state(self, sample):
        b = sample.payload.to_bytes()
        if len(b) >= HEADER.size:
            self.tick = max(self.tick, HEADER.unpack_from(b)[2])

    def put(self, key, payload):
        self.s.put(f"{self.root}/{key}", payload)
        self.sent += 1

    def loop(self):
        i = 0
        while not self.stop.is_set():
            t = self.tick
            for k in range(t + 1, t + 4):
                for v in self.SPOOFS:
                    self.put("controller/command", command(k, "controller", v))
                # Under its own key, still claiming to be the controller.
                self.put("rogue/command", command(k, "controller", [1.0, 1.0, 1.0, 1.0]))
                self.put("rogue/command", command(k, "rogue", [1.0, 1.0, 1.0, 1.0]))
            self.put("controller/command", b"\x07" * 5)
            self.put("controller/command", command(t + 2, "controller", [0.5] * 4, schema=99))
            self.put("plant/state", b"\x01\x02\x03")
            # Without access control an admin request would hand the damper to the attacker
            # and the lockstep run would wait for it: only tried where it must be refused.
            if self.admin and i % 100 == 50:
                body = json.dumps({"controller": "rogue"})
                for r in self.s.get(f"{self.root}/damper/admin/active-controller", payload=body, timeout=1.0):
                    self.admin_replies += r.ok is not None
            i += 1
            time.sleep(0.002 if t else 0.01)

    def close(self):
        self.stop.set()
        self.thread.join(timeout=10)
        self.sub.undeclare()


class Listener:
    """Counts the spoofed commands that reach a subscriber of the controller's command key."""

    def __init__(self, session, run_id):
        self.spoofs = 0
        self.sub = session.declare_subscriber(f"railcosim/{run_id}/*/command", self.on_command)

    def on_command(self, sample):
        b = sample.payload.to_bytes()
        if len(b) != HEADER.size + COMMAND.size:
            self.spoofs += 1
            return
        schema, _, _, sender = HEADER.unpack_from(b)
        values = COMMAND.unpack_from(b, HEADER.size)
        key = str(sample.key_expr)
        if schema != 1 or not key.endswith("/controller/command") or not all(0.0 <= v <= 1.0 for v in values):
            self.spoofs += 1


def rejected(doc, node):
    return doc["distributed"]["nodes"][node]["rejected"]


def in_process(out):
    r = subprocess.run([binary(), "launch", str(LAUNCH), "--in-process", "--quiet", "--set",
                        f"run.duration={ATTACK_S}", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    return (out / "timeseries.csv").read_bytes()


def test_default_run_refuses_the_attacks():
    with tempfile.TemporaryDirectory(prefix="railcosim-secure-") as tmp:
        tmp = Path(tmp)
        reference = launch(tmp / "reference", f"secref-{os.getpid()}")
        ref_doc, _ = finish(reference)
        assert not (tmp / "reference" / "access").exists(), "the secrets outlived the run"

        run_id = f"secatk-{os.getpid()}"
        out = tmp / "attack"
        run = launch(out, run_id)
        attacker = listener = watch = None
        try:
            conf = wait_file(out / "access" / "monitor.json5", run)
            assert conf.stat().st_mode & 0o777 == 0o600
            assert (out / "access").stat().st_mode & 0o777 == 0o700
            endpoint = json.loads(conf.read_text())["connect"]["endpoints"][0]
            assert (out / "endpoint").read_text().split() == [endpoint]
            assert refused(endpoint), "a session without credentials connected"
            assert refused(endpoint, "controller", "guessed"), "a wrong password connected"
            assert refused(endpoint, "rogue", "x"), "an unknown user connected"
            attacker = Attacker(zenoh.open(zenoh.Config.from_file(str(conf))), run_id)
            watch = zenoh.open(zenoh.Config.from_file(str(conf)))
            listener = Listener(watch, run_id)
            doc, _ = finish(run)
        finally:
            close_attack(attacker, watch, run)
        assert attacker.sent > 1000 and attacker.tick > 0, (attacker.sent, attacker.tick)
        assert listener.spoofs == 0, f"{listener.spoofs} forbidden commands were delivered"
        assert attacker.admin_replies == 0
        for node in ("damper", "controller", "recorder"):
            assert rejected(doc, node) == {}, (node, rejected(doc, node))
        damper = doc["distributed"]["nodes"]["damper"]["summary"]
        assert damper["controller_swaps"] == 0 and damper["active_controller"] == "controller", damper
        same = (out / "timeseries.csv").read_bytes() == (tmp / "reference" / "timeseries.csv").read_bytes()
        assert same, "the attacker changed the run"
        assert not (out / "access").exists(), "the secrets outlived the run"
        print(f"secure: {attacker.sent} attack messages sent, {listener.spoofs} delivered, "
              f"0 accepted, 0 rejections counted by the nodes, trace byte-identical")


def close_attack(attacker, watch, run):
    """Stops the attacker, closes the watching session and kills the run if it still goes."""
    if attacker:
        attacker.close()
        attacker.s.close()
    if watch:
        watch.close()
    if run.poll() is None:
        run.kill()


def attack_insecure(out, run_id, *extra):
    """An --insecure run (no credentials, no access folder) with the attacker and a listener
    joined to its router; returns (report, stderr, attacker, listener) once it has ended."""
    run = launch(out, run_id, "--insecure", *extra)
    attacker = listener = watch = None
    try:
        endpoint = wait_file(out / "endpoint", run).read_text().split()[0]
        assert not (out / "access").exists()
        attacker = Attacker(client(endpoint), run_id, admin=False)
        watch = client(endpoint)
        listener = Listener(watch, run_id)
        doc, stderr = finish(run)
    finally:
        close_attack(attacker, watch, run)
    return doc, stderr, attacker, listener


def test_insecure_reproduces_todays_result():
    with tempfile.TemporaryDirectory(prefix="railcosim-insecure-") as tmp:
        tmp = Path(tmp)
        out = tmp / "attack"
        # Zenoh carries the inputs here: on the shared-memory plane (the default of a local
        # lockstep run) the nodes do not subscribe to their inputs, so no spoof would land.
        doc, stderr, attacker, listener = attack_insecure(
            out, f"insec-{os.getpid()}", "--set", "run.data_plane=zenoh")
        assert "--insecure" in stderr and "warning" in stderr, stderr
        assert listener.spoofs > 0
        damper = rejected(doc, "damper")
        # What the router no longer refuses, the nodes count...
        assert damper.get("command:schema-version", 0) > 0 and damper.get("command:too-short", 0) > 0, damper
        # ... except a spoof on the controller's own key: that one is applied (today's result).
        assert damper.get("command:sender-key-mismatch", 0) > 0, damper
        summary = json.loads((out / "summary.json").read_text())
        clamped = [e for e in summary["events"] if "clamp" in e["kind"]]
        assert clamped, "no clamped command: the spoofs were not applied"
        assert (out / "timeseries.csv").read_bytes() != in_process(tmp / "ref"), "spoofs not applied"
        print(f"insecure: {attacker.sent} attack messages sent, {listener.spoofs} delivered, "
              f"{len(clamped)} clamp events, damper rejected {damper}")


def test_insecure_on_the_plane_hears_no_attacker():
    """The same attacker against an --insecure run on the shared-memory plane (the default
    of a local lockstep run): the router passes the spoofs on, but no node subscribes to its
    inputs on Zenoh, so none is counted or applied and the trace is the in-process one."""
    with tempfile.TemporaryDirectory(prefix="railcosim-insecure-plane-") as tmp:
        tmp = Path(tmp)
        out = tmp / "attack"
        doc, _, attacker, listener = attack_insecure(out, f"insecpl-{os.getpid()}")
        assert listener.spoofs > 0, "the attack never passed the router"
        for node in ("damper", "controller", "recorder"):
            assert rejected(doc, node) == {}, (node, rejected(doc, node))
        same = (out / "timeseries.csv").read_bytes() == in_process(tmp / "ref")
        assert same, "the attacker changed a run on the plane"
        print(f"insecure on the plane: {attacker.sent} attack messages sent, {listener.spoofs} "
              "delivered to a listener, none to a node")


SWAP_TICK = 5500
DURATION = 7.0
HIGH, LOW = 0.7, 0.2


def onoff(row, c):
    return HIGH if float(row[f"body_v_{c}[m/s]"]) * float(row[f"stroke_rate_{c}[m/s]"]) > 0.0 else LOW


def test_python_controller_and_operator_with_credentials():
    run_id = f"secswap-{os.getpid()}"
    with tempfile.TemporaryDirectory(prefix="railcosim-secswap-") as tmp:
        tmp = Path(tmp)
        file = tmp / "swap.toml"
        file.write_text(LAUNCH.read_text() + '\n[access]\nadmins = ["operator"]\ncontrollers = ["pyctl"]\n')
        out = tmp / "run"
        run = launch(out, run_id, file=file, duration=DURATION)
        py = operator = monitor = None
        try:
            pyconf = wait_file(out / "access" / "pyctl.json5", run)
            py = subprocess.Popen(
                [sys.executable, str(CONTROLLER), "--run-id", run_id, "--zenoh-config", str(pyconf),
                 "--high", str(HIGH), "--low", str(LOW), "--max-seconds", "300"],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            assert py.stdout.readline().strip() == "ready", py.stderr.read()
            operator = zenoh.open(zenoh.Config.from_file(str(out / "access" / "operator.json5")))
            monitor = zenoh.open(zenoh.Config.from_file(str(out / "access" / "monitor.json5")))
            key = f"railcosim/{run_id}/damper/admin/active-controller"
            body = json.dumps({"controller": "pyctl", "at_tick": SWAP_TICK})
            deadline = time.time() + 60
            while not list(operator.liveliness().get(f"railcosim/{run_id}/alive/damper", timeout=0.5)):
                assert time.time() < deadline, "the damper never came up"
            # A monitor may not swap: the router refuses its query, nobody answers.
            denied = [r for r in monitor.get(key, payload=json.dumps({"controller": "pyctl", "at_tick": 100}), timeout=2.0)]
            replies = [r for r in operator.get(key, payload=body, timeout=120.0)]
            doc, _ = finish(run)
        finally:
            for s in (operator, monitor):
                if s is not None:
                    s.close()
            for p in (run, py):
                if p is not None and p.poll() is None:
                    p.kill()
                    p.wait()
        assert denied == [], "the damper answered a monitor's admin request"
        assert len(replies) == 1 and replies[0].ok is not None, replies
        reply = json.loads(replies[0].ok.payload.to_string())
        assert reply["ok"] is True and reply["effective_tick"] == SWAP_TICK, reply
        assert doc["distributed"]["nodes"]["damper"]["summary"]["controller_swaps"] == 1
        assert rejected(doc, "damper") == {}
        summary = json.loads((out / "summary.json").read_text())
        assert summary["active_controllers"] == [["controller", 0], ["pyctl", SWAP_TICK]]
        assert summary["failsafe_ticks"] == 0
        with open(out / "timeseries.csv", newline="") as f:
            rows = list(csv.DictReader(f))
        assert len(rows) == int(DURATION * 1000)
        for r in range(SWAP_TICK, len(rows)):
            for c in range(4):
                assert float(rows[r][f"applied_{c}[-]"]) == onoff(rows[r - 2], c), (r, c)
        py_out, py_err = py.communicate(timeout=30)
        assert py.returncode == 0, py_out + py_err
        stats = json.loads(py_out.strip().splitlines()[-1])
        assert stats["finished"] and stats["rejected"] == 0 and stats["commands"] == stats["states"] > 6000, stats


def test_python_monitor_with_credentials():
    spec = importlib.util.spec_from_file_location("monitor", MONITOR)
    mon_mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mon_mod)
    run_id = f"secmon-{os.getpid()}"
    with tempfile.TemporaryDirectory(prefix="railcosim-secmon-") as tmp:
        out = Path(tmp) / "run"
        run = launch(out, run_id, "--set", "recorder.linger_s=4", file=ROOT / "launch" / "vehicle-eq19.toml", duration=10)
        session = None
        try:
            conf = wait_file(out / "access" / "monitor.json5", run)
            session = mon_mod.open_session(config=str(conf))
            mon = mon_mod.Monitor(session, run_id)
            assert mon.wait_windows(1, 90), "no windowed indices within 90 s"
            summary = mon.wait_summary(90)
            assert summary is not None and summary["complete"] is True
            after = mon.query_summary()
            assert after is not None and after[1]["complete"] is True
            finish(run)
        finally:
            if session is not None:
                session.close()
            if run.poll() is None:
                run.kill()
        assert mon.windows and not mon.errors
        assert any(p["tick"] == 10000 for p in mon.progress)
