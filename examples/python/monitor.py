#!/usr/bin/env python3
"""Live monitor of a railcosim run over Zenoh (PyPI package ``eclipse-zenoh``).

While a run goes, its recorder publishes JSON (encoding ``application/json``) under
``railcosim/<run>/``:

==============================  ==========================================================
``recorder/indices``            every second: ride indices over the last 5 s at the CG and
                                above each bogie (Sperling ride quality / comfort vertical
                                and lateral, ISO 2631 a_w, EN 12299 N_MV so far, rms)
``recorder/progress``           every second: ``{"tick", "end_tick", "t"}``
``recorder/events``             gaps and fail-safe intervals the recorder closed
``events``                      every node's events: rejected messages, stale inputs,
                                deadline misses, fail-safe enter/exit, controller swaps
``recorder/summary``            the final summary at the end; also a queryable: during
                                the run it answers with a snapshot (``"complete": false``),
                                after it (``recorder.linger_s`` > 0) with the final summary
==============================  ==========================================================

The launcher normally embeds its own router on a random loopback port. To watch a run,
give it a router you know, for example this monitor itself in router mode::

    python3 examples/python/monitor.py --listen tcp/127.0.0.1:7447 &
    railcosim launch launch/vehicle-eq19.toml --connect tcp/127.0.0.1:7447 --run-id demo

or any Zenoh router (``zenohd -l tcp/127.0.0.1:7447``) with the monitor as a client::

    python3 examples/python/monitor.py --connect tcp/127.0.0.1:7447 --run demo

Add ``--set recorder.linger_s=5`` to the launch to query the final summary after the end
(``--query`` here).
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
from typing import Any, Callable, Optional

import zenoh

ROOT = "railcosim"


def open_session(connect: Optional[str] = None, listen: Optional[str] = None,
                 config: Optional[str] = None) -> zenoh.Session:
    """A client session of the router at ``connect``, or a router listening on ``listen``;
    with ``config``, the Zenoh config file as it is (a secure run's
    ``<run>/access/monitor.json5``: endpoint and credentials)."""
    if config:
        return zenoh.open(zenoh.Config.from_file(config))
    conf = zenoh.Config()
    conf.insert_json5("scouting/multicast/enabled", "false")
    if listen:
        conf.insert_json5("mode", '"router"')
        conf.insert_json5("listen/endpoints", json.dumps([listen]))
    else:
        conf.insert_json5("mode", '"client"')
        conf.insert_json5("connect/endpoints", json.dumps([connect or "tcp/127.0.0.1:7447"]))
    return zenoh.open(conf)


class Monitor:
    """Subscribes to one run (``run="*"``: any run) and keeps what arrives.

    ``windows``, ``progress``, ``events`` and ``summary`` hold the decoded JSON;
    ``encodings`` the encoding of every sample; ``on_window``, ``on_event`` and
    ``on_summary`` are called from Zenoh's thread.
    """

    def __init__(self, session: zenoh.Session, run: str = "*",
                 on_window: Optional[Callable[[dict], None]] = None,
                 on_event: Optional[Callable[[dict], None]] = None,
                 on_summary: Optional[Callable[[dict], None]] = None):
        self.session = session
        self.run = run
        self.windows: list[dict] = []
        self.progress: list[dict] = []
        self.events: list[dict] = []
        self.summary: Optional[dict] = None
        self.encodings: list[str] = []
        self.errors: list[str] = []
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._on_window, self._on_event, self._on_summary = on_window, on_event, on_summary
        base = f"{ROOT}/{run}"
        self._subs = [
            session.declare_subscriber(f"{base}/recorder/*", self._recorder),
            session.declare_subscriber(f"{base}/events", self._events),
        ]

    def _decode(self, sample: zenoh.Sample) -> Optional[Any]:
        enc = str(sample.encoding)
        try:
            value = json.loads(sample.payload.to_bytes())
        except ValueError as e:
            with self._lock:
                self.errors.append(f"{sample.key_expr}: not JSON ({e})")
            return None
        with self._lock:
            self.encodings.append(enc)
        return value

    def _recorder(self, sample: zenoh.Sample) -> None:
        key = str(sample.key_expr)
        value = self._decode(sample)
        if value is None:
            return
        if key.endswith("/indices"):
            with self._lock:
                self.windows.append(value)
            if self._on_window:
                self._on_window(value)
        elif key.endswith("/progress"):
            with self._lock:
                self.progress.append(value)
        elif key.endswith("/events"):
            for e in value if isinstance(value, list) else [value]:
                self._event(e)
        elif key.endswith("/summary"):
            with self._lock:
                self.summary = value
            if self._on_summary:
                self._on_summary(value)
            self._done.set()

    def _events(self, sample: zenoh.Sample) -> None:
        value = self._decode(sample)
        if value is not None:
            self._event(value)

    def _event(self, e: dict) -> None:
        with self._lock:
            self.events.append(e)
        if self._on_event:
            self._on_event(e)

    def wait_summary(self, timeout: float) -> Optional[dict]:
        """Blocks until the final summary arrived (or ``timeout`` [s] passed)."""
        self._done.wait(timeout)
        return self.summary

    def wait_windows(self, n: int, timeout: float) -> bool:
        """Blocks until ``n`` windows arrived (or ``timeout`` [s] passed)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self._lock:
                if len(self.windows) >= n:
                    return True
            time.sleep(0.02)
        return False

    def query_summary(self, timeout: float = 5.0) -> Optional[tuple[str, dict]]:
        """Asks the recorder for its summary: (encoding, JSON), or None without an answer."""
        run = self.run if self.run != "*" else "*"
        for reply in self.session.get(f"{ROOT}/{run}/recorder/summary", timeout=timeout):
            if reply.ok is not None:
                return str(reply.ok.encoding), json.loads(reply.ok.payload.to_bytes())
        return None

    def close(self) -> None:
        for s in self._subs:
            s.undeclare()


def format_window(w: dict) -> str:
    """One line per point: Sperling Wz (quality/comfort, vertical/lateral), a_w, N_MV."""
    lines = [f"t = {w.get('t', 0.0):7.2f} s, last {w.get('window_s', 0.0):.0f} s:"]
    for p in w.get("points", []):
        sv, sl = p.get("sperling_vertical", {}), p.get("sperling_lateral", {})
        n_mv = p.get("n_mv")
        lines.append(
            f"  {p.get('point', '?'):<5} RQ z {sv.get('ride_quality', float('nan')):5.2f}"
            f"  RC z {sv.get('ride_comfort', float('nan')):5.2f}"
            f"  RQ y {sl.get('ride_quality', float('nan')):5.2f}"
            f"  RC y {sl.get('ride_comfort', float('nan')):5.2f}"
            f"  a_w Wk {p.get('a_w_vertical_wk', float('nan')):.4f} m/s^2"
            f"  rms z {p.get('rms_vertical', float('nan')):.4f} m/s^2"
            f"  N_MV {'-' if n_mv is None else f'{n_mv:.2f}'}")
    return "\n".join(lines)


def format_event(e: dict) -> str:
    extra = {k: v for k, v in e.items() if k not in ("tick", "t", "node", "kind")}
    return f"event t = {e.get('t', 0.0):.3f} s {e.get('node', '?')}: {e.get('kind', '?')} {json.dumps(extra)}"


def main(argv: Optional[list[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--connect", help="router endpoint to join as a client (default tcp/127.0.0.1:7447)")
    ap.add_argument("--listen", help="be the router, listening on this endpoint")
    ap.add_argument("--zenoh-config", help="Zenoh config file, e.g. <run>/access/monitor.json5 of a secure run")
    ap.add_argument("--run", default="*", help="run id to watch (default: any)")
    ap.add_argument("--json", action="store_true", help="print the raw JSON windows")
    ap.add_argument("--query", action="store_true", help="query the summary once the run ended")
    ap.add_argument("--timeout", type=float, default=0.0, help="give up after this many seconds (0: never)")
    ap.add_argument("--once", action="store_true", help="exit after the final summary")
    a = ap.parse_args(argv)

    def show(w: dict) -> None:
        print(json.dumps(w) if a.json else format_window(w), flush=True)

    def event(e: dict) -> None:
        print(format_event(e), flush=True)

    def done(s: dict) -> None:
        ride = {p["point"]: p.get("headline") for p in s.get("ride", [])}
        print(f"final summary: {s.get('ticks_recorded')} ticks, complete = {s.get('complete')}, "
              f"settle {s.get('settle_s')} s, record {s.get('record_s')} s", flush=True)
        for name, h in ride.items():
            if h:
                print(f"  {name:<5} rms z {h['rms_acc_vertical']:.4f} m/s^2, RQ z {h['wz_quality_vertical']:.3f}, "
                      f"RC z {h['wz_comfort_vertical']:.3f}, a_w Wk {h['a_w_vertical_wk']:.4f}, N_MV {h['n_mv']:.3f}",
                      flush=True)

    session = open_session(a.connect, a.listen, a.zenoh_config)
    mon = Monitor(session, a.run, on_window=show, on_event=event, on_summary=done)
    print(f"monitoring {ROOT}/{a.run}/ ({'router on ' + a.listen if a.listen else 'client of ' + (a.connect or 'tcp/127.0.0.1:7447')})",
          file=sys.stderr, flush=True)
    start = time.monotonic()
    try:
        while True:
            if mon.wait_summary(0.2) is not None:
                if a.once:
                    break
                time.sleep(0.2)
            if a.timeout and time.monotonic() - start > a.timeout:
                print("timeout", file=sys.stderr)
                return 1
    except KeyboardInterrupt:
        pass
    if a.query:
        got = mon.query_summary()
        print("query: " + ("no answer" if got is None else f"{got[0]}, complete = {got[1].get('complete')}"), flush=True)
    mon.close()
    session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
