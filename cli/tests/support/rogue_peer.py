#!/usr/bin/env python3
"""A hostile Zenoh peer for the remote-run tests: once it sees a robot state it
publishes motor commands the sim must never apply, and prints what it sent as
one JSON line.

--send malformed: random bytes, a wrong wire version, a wrong length, and
                  well-formed commands with NaN forces, `--each` of every kind.
--send valid:     well-formed commands with a plausible force for the current
                  tick (only access control keeps them out).
"""

import argparse
import json
import os
import struct
import sys
import time

import zenoh

HEADER = struct.Struct("<HHI")
COMMAND = struct.Struct("<QQdddQIIIBB")
ROBOT_STATE_SIZE = 96
COMMAND_TYPE_ID = 2


def command(seq: int, sim_time_ns: int, force: float, version: int = 1, extra: bytes = b"") -> bytes:
    payload = COMMAND.pack(seq, sim_time_ns, force, force, 0.0, 0, 0, 0, 0, 1, 0) + extra
    return HEADER.pack(version, COMMAND_TYPE_ID, len(payload)) + payload


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--run-id", required=True)
    parser.add_argument("--connect", required=True)
    parser.add_argument("--config")
    parser.add_argument("--send", choices=["malformed", "valid"], required=True)
    parser.add_argument("--each", type=int, default=5)
    args = parser.parse_args()

    config = zenoh.Config.from_file(args.config) if args.config else zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps([args.connect]))
    config.insert_json5("scouting/multicast/enabled", "false")
    try:
        session = zenoh.open(config)
    except Exception as e:  # refused at the handshake: the expected fate of an impostor
        print("ready", flush=True)
        print(json.dumps({"connected": False, "error": str(e)}), flush=True)
        return 0
    key = f"granhop/{args.run_id}/command"
    states = session.declare_subscriber(f"granhop/{args.run_id}/state")
    session.liveliness().declare_token(f"granhop-subscribers/{args.run_id}/state/rogue-{os.getpid()}")
    publisher = session.declare_publisher(key)
    print("ready", flush=True)
    sent = {"connected": True, "random": 0, "wrong_version": 0, "wrong_length": 0, "nan": 0, "valid": 0}
    deadline = time.monotonic() + 30
    latest = None
    while time.monotonic() < deadline:
        sample = states.try_recv()
        if sample is None:
            time.sleep(0.001)
            if latest is None:
                continue
        else:
            data = sample.payload.to_bytes()
            if len(data) == 8 + ROBOT_STATE_SIZE:
                latest = struct.unpack_from("<QQ", data, 8)
        if latest is None:
            continue
        seq, sim_time_ns = latest
        # Read no more states: a subscriber that stops reading would hold up the
        # publisher (blocking congestion control), which is not this test's attack.
        states.undeclare()
        # Aim where it counts: wait until the sim side's command subscriber is seen.
        while not publisher.matching_status.matching and time.monotonic() < deadline:
            time.sleep(0.001)
        sent["matched"] = publisher.matching_status.matching
        if args.send == "malformed":
            for _ in range(args.each):
                publisher.put(os.urandom(37))
                publisher.put(command(seq, sim_time_ns, 1.0, version=7))
                publisher.put(command(seq, sim_time_ns, 1.0, extra=b"\0\0\0"))
                publisher.put(command(seq, sim_time_ns, float("nan")))
            for kind in ("random", "wrong_version", "wrong_length", "nan"):
                sent[kind] += args.each
        else:
            for i in range(args.each):
                publisher.put(command(seq + i, sim_time_ns, 12.345))
            sent["valid"] += args.each
        break
    # Let the puts drain, report, and go without a goodbye (closing a session
    # can wait long for a peer that is gone).
    time.sleep(0.5)
    print(json.dumps(sent), flush=True)
    os._exit(0)


if __name__ == "__main__":
    sys.exit(main())
