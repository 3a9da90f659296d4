#!/usr/bin/env python3
"""Digest of an MCAP recording's message payloads, per topic.

    scripts/mcap_payloads.py runs/five_hops_rft/run.mcap [other.mcap]

For each topic it prints the number of messages and the SHA-256 of their
payloads in the order they were recorded (the timestamps are left out: a
real-time run stamps wall-clock time). Given two files it compares them and
exits 1 when any topic differs. Read with the independent Python `mcap`
reader (`pip install mcap`), not with granhop's own.
"""

import hashlib
import sys

from mcap.reader import make_reader


def digest(path):
    """Topic -> (message count, sha256 of the payloads in recorded order)."""
    hashes = {}
    counts = {}
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            topic = channel.topic
            if topic not in hashes:
                hashes[topic] = hashlib.sha256()
                counts[topic] = 0
            hashes[topic].update(len(message.data).to_bytes(8, "little"))
            hashes[topic].update(message.data)
            counts[topic] += 1
    return {topic: (counts[topic], hashes[topic].hexdigest()) for topic in hashes}


def main(paths):
    if len(paths) not in (1, 2):
        sys.exit(__doc__)
    digests = []
    for path in paths:
        try:
            digests.append(digest(path))
        except Exception as error:  # unreadable, not MCAP, or damaged
            sys.exit(f"{path}: cannot read the recording: {error}")
    for path, table in zip(paths, digests):
        print(path)
        for topic in sorted(table):
            count, sha = table[topic]
            print(f"  {topic:<28} {count:>8}  {sha}")
    if len(digests) == 2:
        first, second = digests
        differing = sorted(t for t in first.keys() | second.keys() if first.get(t) != second.get(t))
        if differing:
            print("payloads differ on: " + ", ".join(differing))
            sys.exit(1)
        print("payloads identical on every topic")


if __name__ == "__main__":
    main(sys.argv[1:])
