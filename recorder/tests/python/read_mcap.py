#!/usr/bin/env python3
"""Reads a granhop MCAP recording with the independent Python `mcap` library.

Usage: read_mcap.py PATH

Prints one JSON object:
  {"topics": {topic: message count}, "schemas": [schema names],
   "metadata": {record name: {key: value}}, "last": {topic: last message},
   "complete": whether the file ends with the MCAP magic,
   "stopped": why reading stopped early, or null}
Every message is decoded with json.loads (a message that is not JSON fails).
A complete file must read without error; one without its end (a killed
recorder) is read up to the first record the library cannot read, and
"stopped" says what that was.
Needs `pip install mcap`.
"""

import json
import sys

from mcap.reader import NonSeekingReader, make_reader

MAGIC = b"\x89MCAP0\r\n"


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    topics = {}
    schemas = set()
    metadata = {}
    last = {}
    with open(sys.argv[1], "rb") as stream:
        complete = stream.read().endswith(MAGIC)
        stream.seek(0)
        stopped = None
        # A file without its end has no footer to seek to: read it front to back.
        reader = make_reader(stream) if complete else NonSeekingReader(stream)
        try:
            # In file order: a reader that sorts by time first reads to the end.
            for schema, channel, message in reader.iter_messages(log_time_order=complete):
                last[channel.topic] = json.loads(message.data)
                topics[channel.topic] = topics.get(channel.topic, 0) + 1
                if schema is not None:
                    schemas.add(schema.name)
        except Exception as error:  # a cut-off record at the end of an incomplete file
            if complete:
                raise
            stopped = f"{type(error).__name__}: {error}"
        summary = reader.get_summary() if complete else None
        if summary is not None:
            schemas.update(s.name for s in summary.schemas.values())
        try:
            for record in reader.iter_metadata():
                metadata[record.name] = dict(record.metadata)
        except Exception:
            if complete:
                raise
    print(json.dumps({"topics": topics, "schemas": sorted(schemas), "metadata": metadata,
                      "last": last, "complete": complete, "stopped": stopped}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
