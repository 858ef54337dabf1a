"""Live monitoring with the real Python Zenoh client (``eclipse-zenoh`` from PyPI).

The test owns a Zenoh router (a Python session in router mode on a free loopback port),
starts a five-process run joined to it (``railcosim launch --connect <ep> --run-id <id>``),
watches it with ``examples/python/monitor.py`` both as a library (``Monitor``, a client of
the router) and as a command (``--once --query``), and checks that the windowed indices
(JSON, encoding ``application/json``) and the final summary arrived, and that summary
queries are answered during the run (snapshot) and after it (``recorder.linger_s``).

The binary is ``$RAILCOSIM_BIN`` (default ``target/release/railcosim``).
"""

import importlib.util
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from railcosim_bin import binary
import zenoh  # noqa: F401  (eclipse-zenoh; .ci/run installs it)

REPO = Path(__file__).resolve().parents[2]
MONITOR = REPO / "examples" / "python" / "monitor.py"


def load_monitor():
    spec = importlib.util.spec_from_file_location("monitor", MONITOR)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_monitor_receives_windows_and_the_final_summary():
    mon_mod = load_monitor()
    ep = f"tcp/127.0.0.1:{free_port()}"
    router = mon_mod.open_session(listen=ep)
    client = mon_mod.open_session(connect=ep)
    run_id = f"pymon-{os.getpid()}"
    mon = mon_mod.Monitor(client, run_id)
    out = Path(tempfile.mkdtemp(prefix="railcosim-pymon-"))
    # The monitor as a command, too: it prints every window and the summary, then queries.
    cli = subprocess.Popen(
        [sys.executable, str(MONITOR), "--connect", ep, "--run", run_id, "--once", "--query", "--timeout", "120"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # The command declares its subscribers before it says so on stderr.
        assert "monitoring" in cli.stderr.readline()
        time.sleep(0.3)
        run = subprocess.Popen(
            [binary(), "launch", str(REPO / "launch" / "vehicle-eq19.toml"), "--quiet",
             "--connect", ep, "--run-id", run_id, "--out", str(out / "run"),
             "--set", "run.duration=10", "--set", "recorder.linger_s=4"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            assert mon.wait_windows(1, 90), "no windowed indices within 90 s"
            snap = mon.query_summary()
            assert snap is not None, "no answer to a summary query during the run"
            enc, doc = snap
            assert enc == "application/json"
            assert doc["complete"] is False and doc["ticks_recorded"] >= 7000
            summary = mon.wait_summary(90)
            assert summary is not None, "no final summary"
            after = mon.query_summary()
            assert after is not None and after[1]["complete"] is True, "no final summary answer while lingering"
            stdout, stderr = run.communicate(timeout=90)
            assert run.returncode == 0, stderr
        finally:
            if run.poll() is None:
                run.kill()
        cli_out, _ = cli.communicate(timeout=60)
        assert cli.returncode == 0
    finally:
        if cli.poll() is None:
            cli.kill()
        mon.close()
        client.close()
        router.close()

    assert mon.encodings and all(e == "application/json" for e in mon.encodings), set(mon.encodings)
    assert not mon.errors
    # Windows of 5 s, every second once 1.5 s settling plus a window have passed.
    assert [w["tick"] for w in mon.windows] == [6999, 7999, 8999, 9999]
    last = mon.windows[-1]
    assert [p["point"] for p in last["points"]] == ["cg", "front", "rear"]
    cg = last["points"][0]
    assert cg["window_s"] == 5.0 and cg["sperling_vertical"]["ride_comfort"] > 0
    # The floor above the bogies moves more than the CG on this pitching response.
    assert last["points"][1]["rms_vertical"] > cg["rms_vertical"]
    assert any(p["tick"] == 10000 for p in mon.progress)
    # The final summary: indices per point, and the live window close to the whole record.
    assert summary["complete"] is True
    head = summary["ride"][0]["headline"]
    assert abs(cg["sperling_vertical"]["ride_comfort"] / head["wz_comfort_vertical"] - 1) < 0.05
    assert summary["meta"]["launch"].startswith("[nodes.controller]")
    # The command printed the windows, the summary and the query answer.
    assert cli_out.count("last 5 s:") == 4, cli_out
    assert "final summary: 10000 ticks, complete = True" in cli_out, cli_out
    assert "query: application/json, complete = True" in cli_out, cli_out
    assert json.loads((out / "run" / "summary.json").read_text())["counts"]["source"] == "node reports"
