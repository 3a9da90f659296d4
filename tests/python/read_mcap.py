#!/usr/bin/env python3
"""Reads a granhop MCAP recording with the independent Python `mcap` library.

Usage: read_mcap.py PATH

Prints one JSON object:
  {"topics": {topic: message count}, "schemas": [schema names],
   "metadata": {record name: {key: value}}, "last": {topic: last message}}
Every message is decoded with json.loads (a message that is not JSON fails).
Needs `pip install mcap`.
"""

import json
import sys

from mcap.reader import make_reader


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    topics = {}
    schemas = set()
    metadata = {}
    last = {}
    with open(sys.argv[1], "rb") as stream:
        reader = make_reader(stream)
        for schema, channel, message in reader.iter_messages():
            last[channel.topic] = json.loads(message.data)
            topics[channel.topic] = topics.get(channel.topic, 0) + 1
            if schema is not None:
                schemas.add(schema.name)
        summary = reader.get_summary()
        if summary is not None:
            schemas.update(s.name for s in summary.schemas.values())
        for record in reader.iter_metadata():
            metadata[record.name] = dict(record.metadata)
    print(json.dumps({"topics": topics, "schemas": sorted(schemas), "metadata": metadata, "last": last}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
