"""Controller-in-the-loop from Python: the on-off skyhook of examples/python/skyhook_controller.py
(eclipse-zenoh, the documented byte layout decoded with struct) joins a five-process lockstep run
of launch/quarter-bump-mr.toml in shadow and takes over live from the Rust Sa-C controller through
the damper's active-controller query. The run completes, and the recorder shows the swap at the
requested tick: summary.json ``active_controllers`` and the CSV's ``active_controller`` column,
with every command applied from that tick on equal to the Python law's answer to the plant state
two ticks before (its command stamped k-1 from the state stamped k-2) and no fail-safe.

The binary is ``$RAILCOSIM_BIN`` (default target/release/railcosim). Lockstep is used so that the
check is exact: the damper waits for the Python commands after the swap.
"""

import csv
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import zenoh

ROOT = Path(__file__).resolve().parents[2]
BIN = os.environ.get("RAILCOSIM_BIN", str(ROOT / "target" / "release" / "railcosim"))
CONTROLLER = ROOT / "examples" / "python" / "skyhook_controller.py"
LAUNCH = ROOT / "launch" / "quarter-bump-mr.toml"
SWAP_TICK = 5500  # inside the 5-10 s dip
DURATION = 7.0
HIGH, LOW = 0.7, 0.2  # levels the Sa-C controller never produces exactly


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def router(port):
    c = zenoh.Config()
    c.insert_json5("mode", '"router"')
    c.insert_json5("listen/endpoints", json.dumps([f"tcp/127.0.0.1:{port}"]))
    c.insert_json5("scouting/multicast/enabled", "false")
    return zenoh.open(c)


def wait_alive(session, run_id, node, timeout=60.0):
    deadline = time.time() + timeout
    while time.time() < deadline:
        if any(r.ok is not None for r in session.liveliness().get(f"railcosim/{run_id}/alive/{node}", timeout=0.5)):
            return
        time.sleep(0.05)
    raise AssertionError(f"node {node} never declared its liveliness token")


def onoff(row, c):
    return HIGH if float(row[f"body_v_{c}[m/s]"]) * float(row[f"stroke_rate_{c}[m/s]"]) > 0.0 else LOW


def test_python_controller_takes_over_live():
    assert Path(BIN).exists(), f"railcosim binary not found at {BIN} (build with cargo build --release or set RAILCOSIM_BIN)"
    port = free_port()
    endpoint = f"tcp/127.0.0.1:{port}"
    run_id = f"pyswap-{os.getpid()}"
    z = router(port)
    py = subprocess.Popen(
        [sys.executable, str(CONTROLLER), "--run-id", run_id, "--connect", endpoint, "--high", str(HIGH), "--low", str(LOW), "--max-seconds", "300"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    run = None
    try:
        assert py.stdout.readline().strip() == "ready", py.stderr.read()
        with tempfile.TemporaryDirectory(prefix="railcosim-pyswap-") as tmp:
            out = Path(tmp) / "run"
            run = subprocess.Popen(
                [BIN, "launch", str(LAUNCH), "--connect", endpoint, "--run-id", run_id, "--set", f"run.duration={DURATION}", "--json", "--quiet", "--out", str(out)],
                stdout=subprocess.PIPE,
                stderr=subprocess.PIPE,
                text=True,
            )
            wait_alive(z, run_id, "damper")
            body = json.dumps({"controller": "pyctl", "at_tick": SWAP_TICK})
            replies = [r for r in z.get(f"railcosim/{run_id}/damper/admin/active-controller", payload=body, timeout=120.0)]
            stdout, stderr = run.communicate(timeout=300)
            assert run.returncode == 0, stdout + stderr
            assert len(replies) == 1 and replies[0].ok is not None, replies
            reply = json.loads(replies[0].ok.payload.to_string())
            assert reply["ok"] is True and reply["effective_tick"] == SWAP_TICK, reply
            assert reply["previous"] == "controller" and reply["controller"] == "pyctl", reply
            doc = json.loads(stdout)
            assert doc["ok"] is True
            assert doc["distributed"]["nodes"]["damper"]["summary"]["controller_swaps"] == 1

            summary = json.loads((out / "summary.json").read_text())
            assert summary["active_controllers"] == [["controller", 0], ["pyctl", SWAP_TICK]], summary["active_controllers"]
            assert summary["failsafe_ticks"] == 0
            assert all(not gaps for gaps in summary["gaps"].values()), summary["gaps"]
            swaps = [e for e in summary["events"] if e["kind"] == "controller-swap"]
            assert [(e["tick"], e["from"], e["to"]) for e in swaps] == [(SWAP_TICK, "controller", "pyctl")]

            with open(out / "timeseries.csv", newline="") as f:
                rows = list(csv.DictReader(f))
            assert len(rows) == int(DURATION * 1000)
            switched = 0
            for r in range(2, len(rows)):
                row = rows[r]
                assert row["active_controller"] == ("controller" if r < SWAP_TICK else "pyctl"), r
                for c in range(4):
                    applied = float(row[f"applied_{c}[-]"])
                    if r < SWAP_TICK:
                        assert applied == float(rows[r - 1][f"command_{c}[-]"]), (r, c)
                    else:
                        assert applied == onoff(rows[r - 2], c), (r, c, applied)
                        switched += applied == HIGH
            assert switched > 100, "the Python law never asked for the high level"

        py_out, py_err = py.communicate(timeout=30)
        assert py.returncode == 0, py_out + py_err
        stats = json.loads(py_out.strip().splitlines()[-1])
        assert stats["finished"] and stats["rejected"] == 0 and stats["commands"] == stats["states"] > 6000, stats
    finally:
        for p in (run, py):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait()
        z.close()
