#!/usr/bin/env python3
"""Print a granhop run's robot state, received over Zenoh (eclipse-zenoh from PyPI).

    pip install eclipse-zenoh
    python3 docs/python/state_client.py --run-id RUN --connect tcp/127.0.0.1:7447

Connect to a `granhop bridge` (or any granhop process on `--transport zenoh`
that listens). Each state is printed as one JSON line, once: copies the sim
sent again while waiting for an answer are skipped. See docs/REMOTE.md for
the wire format: an 8-byte header (wire version u16, type id u16, payload
length u32, little-endian) and the fields in declaration order.
"""

import argparse
import json
import struct
import sys
import time
import uuid

import zenoh

WIRE_VERSION = 1
ROBOT_STATE_TYPE_ID = 1
HEADER = struct.Struct("<HHI")
ROBOT_STATE = struct.Struct("<QQ6dQd3I4B")
ROBOT_STATE_FIELDS = (
    "seq sim_time_ns body_height_m foot_height_m body_velocity_mps foot_velocity_mps "
    "ground_force_n applied_force_n touchdown_time_ns touchdown_foot_height_m touchdown_count "
    "missed_commands "
    "rejected_commands ground_phase fallback_active run_status failure"
).split()


def decode_state(data: bytes) -> dict:
    """The RobotState in `data`, after checking the header; ValueError if it is not one."""
    if len(data) < HEADER.size:
        raise ValueError(f"{len(data)} bytes, shorter than the header")
    version, type_id, length = HEADER.unpack_from(data)
    if version != WIRE_VERSION or type_id != ROBOT_STATE_TYPE_ID:
        raise ValueError(f"wire version {version}, type id {type_id}: not a RobotState")
    if length != ROBOT_STATE.size or len(data) != HEADER.size + length:
        raise ValueError(f"payload of {len(data) - HEADER.size} bytes, expected {ROBOT_STATE.size}")
    return dict(zip(ROBOT_STATE_FIELDS, ROBOT_STATE.unpack_from(data, HEADER.size)))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run-id", required=True)
    parser.add_argument("--connect", action="append", required=True, help="e.g. tcp/127.0.0.1:7447")
    parser.add_argument("--config", help="zenoh JSON5 config (TLS, user/password)")
    parser.add_argument("--count", type=int, default=0, help="stop after this many states (0: no limit)")
    parser.add_argument(
        "--idle-timeout", type=float, default=3.0, help="stop when no state came for this long after the first, s"
    )
    args = parser.parse_args()

    config = zenoh.Config.from_file(args.config) if args.config else zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", json.dumps(args.connect))
    config.insert_json5("scouting/multicast/enabled", "false")
    session = zenoh.open(config)
    subscriber = session.declare_subscriber(f"granhop/{args.run_id}/state")
    # Announce the subscriber: a bridge forwards a topic once it has subscribers.
    token = session.liveliness().declare_token(
        f"granhop-subscribers/{args.run_id}/state/python-{uuid.uuid4().hex}"
    )
    print("subscribed", flush=True)
    received, last = 0, None
    previous, repeats = None, 0
    while True:
        sample = subscriber.try_recv()
        if sample is None:
            if last is not None and time.monotonic() - last > args.idle_timeout:
                break  # the run is over
            time.sleep(0.001)
            continue
        last = time.monotonic()
        data = sample.payload.to_bytes()
        if data == previous:
            # A lockstep sim sends a state again while its answer is missing
            # (timing.state_resend_s): the same bytes, printed once.
            repeats += 1
            continue
        previous = data
        try:
            state = decode_state(data)
        except ValueError as e:
            print(f"refused: {e}", file=sys.stderr)
            continue
        print(json.dumps(state), flush=True)
        received += 1
        if (args.count and received >= args.count) or state["run_status"] != 0:
            break
    if repeats:
        print(f"skipped {repeats} resent copies", file=sys.stderr)
    try:
        token.undeclare()
        session.close()
    except zenoh.ZError as e:  # the peer may have gone with the run
        print(f"closing: {e}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
