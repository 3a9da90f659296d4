#!/usr/bin/env python3
"""Checks a granhop recording with frames the way Foxglove's own tools see it.

Usage: check_foxglove.py PATH

1. `pymcap-cli doctor PATH` must pass (MCAP container specification).
2. Every message on the scene channels is decoded with Foxglove's published
   protobuf schemas (`foxglove-schemas-protobuf`): /frames as
   foxglove.PointCloud, /robot as foxglove.SceneUpdate, /tf as
   foxglove.FrameTransforms; the schema names recorded must be those types.

Prints one JSON object: {"doctor": exit code, "counts": {topic: n},
"schemas": {topic: schema name}, "points": [points per cloud],
"fields": [field names of the first cloud], "foot_size": [x, y, z],
"children": [child frames of the first FrameTransforms], "first_point": [...]}.
Needs `pip install mcap pymcap-cli foxglove-schemas-protobuf`.
"""

import json
import struct
import subprocess
import sys

from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap.reader import make_reader

TYPES = {"/frames": PointCloud, "/robot": SceneUpdate, "/tf": FrameTransforms}


def main() -> int:
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    path = sys.argv[1]
    doctor = subprocess.run(["pymcap-cli", "doctor", path], capture_output=True, text=True)
    if doctor.returncode != 0:
        print(doctor.stdout + doctor.stderr, file=sys.stderr)
    out = {"doctor": doctor.returncode, "counts": {}, "schemas": {}, "points": []}
    with open(path, "rb") as stream:
        for schema, channel, message in make_reader(stream).iter_messages():
            kind = TYPES.get(channel.topic)
            if kind is None:
                continue
            decoded = kind()
            decoded.ParseFromString(message.data)
            out["counts"][channel.topic] = out["counts"].get(channel.topic, 0) + 1
            out["schemas"][channel.topic] = schema.name
            if kind is PointCloud:
                out["points"].append(len(decoded.data) // decoded.point_stride)
                if "fields" not in out:
                    out["fields"] = [f.name for f in decoded.fields]
                    out["first_point"] = list(struct.unpack_from("<5f", decoded.data, 0))
            elif kind is SceneUpdate and "foot_size" not in out:
                foot = next(e for e in decoded.entities if e.id == "foot")
                size = foot.cubes[0].size
                out["foot_size"] = [size.x, size.y, size.z]
            elif kind is FrameTransforms and "children" not in out:
                out["children"] = [t.child_frame_id for t in decoded.transforms]
    print(json.dumps(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
