"""The Foxglove well-known schemas this project writes, as JSON Schema (MCAP ``jsonschema``
schemas for ``json`` messages): field names and nesting as Foxglove publishes them
(foxglove.LaserScan, FrameTransforms, PoseInFrame, PosesInFrame, Log, Grid, SceneUpdate),
limited to the fields written here. A viewer picks its renderer by the schema *name*; the
JSON Schema documents and validates the messages. Bytes (``Grid.data``) are base64 strings,
as Foxglove's JSON encoding expects.
"""

from __future__ import annotations

import json
from typing import Any

NUMBER: dict[str, Any] = {"type": "number"}
INTEGER: dict[str, Any] = {"type": "integer"}
STRING: dict[str, Any] = {"type": "string"}


def _object(**properties: dict[str, Any]) -> dict[str, Any]:
    return {"type": "object", "properties": properties}


def _array(items: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": items}


TIME = _object(sec=INTEGER, nsec=INTEGER)
VECTOR3 = _object(x=NUMBER, y=NUMBER, z=NUMBER)
QUATERNION = _object(x=NUMBER, y=NUMBER, z=NUMBER, w=NUMBER)
POSE = _object(position=VECTOR3, orientation=QUATERNION)
COLOR = _object(r=NUMBER, g=NUMBER, b=NUMBER, a=NUMBER)

LASER_SCAN = _object(
    timestamp=TIME,
    frame_id=STRING,
    pose=POSE,
    start_angle=NUMBER,
    end_angle=NUMBER,
    ranges=_array(NUMBER),
    intensities=_array(NUMBER),
)
FRAME_TRANSFORM = _object(
    timestamp=TIME,
    parent_frame_id=STRING,
    child_frame_id=STRING,
    translation=VECTOR3,
    rotation=QUATERNION,
)
FRAME_TRANSFORMS = _object(transforms=_array(FRAME_TRANSFORM))
POSE_IN_FRAME = _object(timestamp=TIME, frame_id=STRING, pose=POSE)
POSES_IN_FRAME = _object(timestamp=TIME, frame_id=STRING, poses=_array(POSE))
LOG = _object(
    timestamp=TIME,
    level={"type": "integer", "description": "0 unknown, 1 debug, 2 info, 3 warning, 4 error"},
    message=STRING,
    name=STRING,
    file=STRING,
    line=INTEGER,
)
PACKED_ELEMENT_FIELD = _object(
    name=STRING,
    offset=INTEGER,
    type={"type": "integer", "description": "1 uint8, 2 int8, ... 7 float32, 8 float64"},
)
GRID = _object(
    timestamp=TIME,
    frame_id=STRING,
    pose=POSE,
    column_count=INTEGER,
    cell_size=_object(x=NUMBER, y=NUMBER),
    row_stride=INTEGER,
    cell_stride=INTEGER,
    fields=_array(PACKED_ELEMENT_FIELD),
    data={"type": "string", "contentEncoding": "base64"},
)
SPHERE = _object(pose=POSE, size=VECTOR3, color=COLOR)
LINE = _object(
    type={"type": "integer", "description": "0 line strip, 1 line loop, 2 line list"},
    pose=POSE,
    thickness=NUMBER,
    scale_invariant={"type": "boolean"},
    points=_array(VECTOR3),
    color=COLOR,
)
TEXT = _object(
    pose=POSE,
    billboard={"type": "boolean"},
    font_size=NUMBER,
    scale_invariant={"type": "boolean"},
    color=COLOR,
    text=STRING,
)
SCENE_ENTITY = _object(
    timestamp=TIME,
    frame_id=STRING,
    id=STRING,
    lifetime=TIME,
    frame_locked={"type": "boolean"},
    spheres=_array(SPHERE),
    lines=_array(LINE),
    texts=_array(TEXT),
)
SCENE_UPDATE = _object(
    deletions=_array(_object(timestamp=TIME, type=INTEGER, id=STRING)),
    entities=_array(SCENE_ENTITY),
)

SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.LaserScan": LASER_SCAN,
    "foxglove.FrameTransforms": FRAME_TRANSFORMS,
    "foxglove.PoseInFrame": POSE_IN_FRAME,
    "foxglove.PosesInFrame": POSES_IN_FRAME,
    "foxglove.Log": LOG,
    "foxglove.Grid": GRID,
    "foxglove.SceneUpdate": SCENE_UPDATE,
}


def schema_bytes(name: str) -> bytes:
    """The JSON Schema of a Foxglove schema, as an MCAP schema record's data."""
    return json.dumps({"title": name, **SCHEMAS[name]}, sort_keys=True).encode()
