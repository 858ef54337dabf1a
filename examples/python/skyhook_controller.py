#!/usr/bin/env python3
"""On-off skyhook controller for railcosim, in Python, over Zenoh (eclipse-zenoh 1.10.2).

Controller-in-the-loop from another language: this process joins a running railcosim run as a
controller with its own id (default ``pyctl``). It subscribes to the plant state
``railcosim/<run>/plant/state``, decodes the documented byte layout with ``struct``, applies
Karnopp's two-state skyhook per damper corner (the high command while the carbody velocity above
the damper and the stroke rate have the same sign, the low command otherwise) and publishes
``DamperCommand`` envelopes on ``railcosim/<run>/<id>/command``. It runs in shadow until the
damper is told to follow it::

    railcosim/<run>/damper/admin/active-controller   {"controller": "pyctl", "at_tick": K}

Byte layout (little-endian, no padding; msgs/src/codec.rs, schema version 1):

* header ``<HHQ16s``: schema u16, kind u16 (2 = plant state, 3 = damper command), tick u64,
  sender (16 bytes, zero padded);
* plant state body: ``t``, then ``acc_vertical[3]``, ``acc_lateral[3]``, ``disp_vertical[3]``,
  ``disp_lateral[3]``, ``stroke[4]``, ``stroke_rate[4]``, ``body_velocity[4]``, ``body_acc[4]``,
  ``body_disp[4]``, ``bogie_velocity[4]``, all f64 (324 bytes with the header);
* damper command body: ``command[4]`` f64 (60 bytes with the header).

Tick protocol: the command computed from the state stamped k is stamped k + 1 (outputs of
tick k+1 come from inputs of tick k), so in lockstep the damper finds the command it waits for.
The process declares the liveliness token ``railcosim/<run>/alive/<id>`` (the damper falls back
to its fail-safe command if it disappears while the controller is active) and exits when the
damper reports the end of the run, on the run's stop signal, or after ``--max-seconds``.
Malformed state payloads are counted, reported once on stderr, and skipped.
"""

import argparse
import json
import math
import struct
import sys
import threading

import zenoh

SCHEMA = 1
KIND_STATE = 2
KIND_COMMAND = 3
HEADER = struct.Struct("<HHQ16s")
STATE_BODY = struct.Struct("<" + "d" * (1 + 4 * 3 + 6 * 4))
COMMAND_BODY = struct.Struct("<4d")
CORNERS = 4


def decode_state(payload):
    """(tick, fields) of a plant-state envelope, or raises ValueError saying what is wrong."""
    if len(payload) != HEADER.size + STATE_BODY.size:
        raise ValueError(f"plant state payload is {len(payload)} bytes, expected {HEADER.size + STATE_BODY.size}")
    schema, kind, tick, _sender = HEADER.unpack_from(payload, 0)
    if schema != SCHEMA:
        raise ValueError(f"schema version {schema}, this controller speaks {SCHEMA}")
    if kind != KIND_STATE:
        raise ValueError(f"message kind {kind}, expected {KIND_STATE} (plant state)")
    v = STATE_BODY.unpack_from(payload, HEADER.size)
    if not all(math.isfinite(x) for x in v):
        raise ValueError("a plant state value is not finite")
    at = 1 + 12  # after t and the four 3-point arrays
    fields = {
        "t": v[0],
        "stroke": v[at:at + 4],
        "stroke_rate": v[at + 4:at + 8],
        "body_velocity": v[at + 8:at + 12],
        "body_acc": v[at + 12:at + 16],
        "body_disp": v[at + 16:at + 20],
        "bogie_velocity": v[at + 20:at + 24],
    }
    return tick, fields


def encode_command(tick, sender, command):
    """A damper-command envelope stamped `tick` from `sender`."""
    return HEADER.pack(SCHEMA, KIND_COMMAND, tick, sender.encode("ascii").ljust(16, b"\0")) + COMMAND_BODY.pack(*command)


def skyhook_onoff(state, high, low):
    """Karnopp's two-state skyhook per corner."""
    return [high if state["body_velocity"][c] * state["stroke_rate"][c] > 0.0 else low for c in range(CORNERS)]


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--run-id", required=True, help="run id (key prefix railcosim/<run>/)")
    p.add_argument("--connect", action="append", default=[], help="Zenoh endpoint, e.g. tcp/127.0.0.1:7447")
    p.add_argument("--zenoh-config", help="Zenoh config file, e.g. <run>/access/<id>.json5 of a secure run (endpoint and credentials)")
    p.add_argument("--id", default="pyctl", help="controller id (sender, 1-16 chars of [A-Za-z0-9_-])")
    p.add_argument("--high", type=float, default=1.0, help="command while z'_c x' > 0, in [0, 1]")
    p.add_argument("--low", type=float, default=0.0, help="command otherwise, in [0, 1]")
    p.add_argument("--max-seconds", type=float, default=600.0, help="give up after this long")
    a = p.parse_args(argv)
    for name, level in (("high", a.high), ("low", a.low)):
        if not 0.0 <= level <= 1.0:
            p.error(f"--{name} must be in [0, 1], got {level}")
    if not (1 <= len(a.id) <= 16 and all(ch.isalnum() or ch in "_-" for ch in a.id)):
        p.error(f"--id {a.id!r} must be 1-16 characters of [A-Za-z0-9_-]")

    if a.zenoh_config:
        conf = zenoh.Config.from_file(a.zenoh_config)
    else:
        conf = zenoh.Config()
        conf.insert_json5("mode", '"client"' if a.connect else '"peer"')
        conf.insert_json5("scouting/multicast/enabled", "false")
        if a.connect:
            conf.insert_json5("connect/endpoints", json.dumps(a.connect))
    session = zenoh.open(conf)
    root = f"railcosim/{a.run_id}"
    pub = session.declare_publisher(f"{root}/{a.id}/command", congestion_control=zenoh.CongestionControl.BLOCK, express=True)
    done = threading.Event()
    stats = {"states": 0, "commands": 0, "rejected": 0}
    # A state and its command are counted together: the final report never sees a state
    # whose command is still being sent on Zenoh's callback thread. The same lock keeps the
    # publisher from being undeclared while a callback is inside `pub.put` (which lets the
    # GIL go): zenoh-python then fails the undeclare with "Already borrowed". Once `closing`
    # is set under the lock, no callback sends again.
    count_lock = threading.Lock()
    closing = threading.Event()
    reported = set()

    def on_state(sample):
        try:
            tick, state = decode_state(bytes(sample.payload.to_bytes()))
        except ValueError as e:
            stats["rejected"] += 1
            if str(e) not in reported:
                reported.add(str(e))
                print(f"{a.id}: rejected plant state: {e}", file=sys.stderr, flush=True)
            return
        with count_lock:
            if closing.is_set():
                return
            stats["states"] += 1
            pub.put(encode_command(tick + 1, a.id, skyhook_onoff(state, a.high, a.low)))
            stats["commands"] += 1

    def on_done(sample):
        key = str(sample.key_expr)
        if key.endswith("/done/damper") or key.endswith("/control/stop"):
            done.set()

    subs = [
        session.declare_subscriber(f"{root}/plant/state", on_state),
        session.declare_subscriber(f"{root}/control/done/damper", on_done),
        session.declare_subscriber(f"{root}/control/stop", on_done),
    ]
    token = session.liveliness().declare_token(f"{root}/alive/{a.id}")
    print("ready", flush=True)
    finished = done.wait(a.max_seconds)
    with count_lock:
        closing.set()
        counts = dict(stats)
    print(json.dumps({"controller": a.id, "finished": finished, **counts}), flush=True)
    token.undeclare()
    for s in subs:
        s.undeclare()
    pub.undeclare()
    session.close()
    return 0 if finished else 1


if __name__ == "__main__":
    sys.exit(main())
