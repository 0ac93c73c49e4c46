"""A run folder as an MCAP file that opens in Foxglove without ROS (the ``mcap`` extra).

JSON messages with JSON schemas. The scene uses Foxglove's well-known schemas (schema names
``foxglove.SceneUpdate``, ``foxglove.FrameTransform``, ``foxglove.PoseInFrame``; the schema
texts here are written from Foxglove's published message definitions, the subset of fields this
file uses), the scalars a plain JSON object per tick for the Plot panel.

Topics (frame ``world``: x forward, y left, z up, metres; log time = run time, from 0 ns):

=================  ======================  ==================================================
``/scene/static``  foxglove.SceneUpdate    once at t = 0: terrain mesh, every phase's support
                                           region, footholds planned and landed, pushes
``/scene/now``     foxglove.SceneUpdate    every tick: COM ball, ZMP, both feet, the support
                                           region now, the horizon's plan (COM, footholds)
``/tf``            foxglove.FrameTransform every tick: ``world`` -> ``com``
``/com/pose``      foxglove.PoseInFrame    every tick: the COM
``/metrics``       vhwalkgen.TickMetrics   every tick: COM, reference, ZMP, support, timing,
                                           SQP status (paths such as ``/metrics.com.x``)
``/summary``       vhwalkgen.Summary       once at t = 0: ``summary.json``
=================  ======================  ==================================================
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from vhwalkgen._extras import require
from vhwalkgen.io.atomic import write_atomic
from vhwalkgen.viz import scene
from vhwalkgen.viz.scene import FOOT_SIZE, RunData

__all__ = ["export_mcap", "require_mcap", "SCHEMAS", "TOPICS"]

FRAME = "world"


# -- schemas -------------------------------------------------------------------------------------


def _number(description: str = "") -> dict[str, Any]:
    return {"type": "number", "description": description} if description else {"type": "number"}


def _object(title: str, properties: dict[str, Any], description: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {"title": title, "type": "object", "properties": properties}
    if description:
        out["description"] = description
    return out


def _array(items: dict[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": items}


_TIME = _object(
    "time",
    {
        "sec": {"type": "integer", "minimum": 0},
        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999},
    },
)
_DURATION = _object(
    "duration",
    {"sec": {"type": "integer"}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}},
)
_VECTOR3 = _object("foxglove.Vector3", {a: _number() for a in "xyz"})
_POINT3 = _object("foxglove.Point3", {a: _number() for a in "xyz"})
_QUATERNION = _object("foxglove.Quaternion", {a: _number() for a in "xyzw"})
_COLOR = _object("foxglove.Color", {c: _number("between 0 and 1") for c in "rgba"})
_POSE = _object("foxglove.Pose", {"position": _VECTOR3, "orientation": _QUATERNION})
_LINE_TYPE = {
    "title": "foxglove.LineType",
    "oneOf": [
        {"title": "LINE_STRIP", "const": 0},
        {"title": "LINE_LOOP", "const": 1},
        {"title": "LINE_LIST", "const": 2},
    ],
}
_PRIMITIVES = {
    "arrows": _object(
        "foxglove.ArrowPrimitive",
        {
            "pose": _POSE,
            "shaft_length": _number(),
            "shaft_diameter": _number(),
            "head_length": _number(),
            "head_diameter": _number(),
            "color": _COLOR,
        },
    ),
    "cubes": _object("foxglove.CubePrimitive", {"pose": _POSE, "size": _VECTOR3, "color": _COLOR}),
    "spheres": _object("foxglove.SpherePrimitive", {"pose": _POSE, "size": _VECTOR3, "color": _COLOR}),
    "lines": _object(
        "foxglove.LinePrimitive",
        {
            "type": _LINE_TYPE,
            "pose": _POSE,
            "thickness": _number(),
            "scale_invariant": {"type": "boolean"},
            "points": _array(_POINT3),
            "color": _COLOR,
            "colors": _array(_COLOR),
            "indices": _array({"type": "integer", "minimum": 0}),
        },
    ),
    "triangles": _object(
        "foxglove.TriangleListPrimitive",
        {
            "pose": _POSE,
            "points": _array(_POINT3),
            "color": _COLOR,
            "colors": _array(_COLOR),
            "indices": _array({"type": "integer", "minimum": 0}),
        },
    ),
    "texts": _object(
        "foxglove.TextPrimitive",
        {
            "pose": _POSE,
            "billboard": {"type": "boolean"},
            "font_size": _number(),
            "scale_invariant": {"type": "boolean"},
            "color": _COLOR,
            "text": {"type": "string"},
        },
    ),
}
_ENTITY = _object(
    "foxglove.SceneEntity",
    {
        "timestamp": _TIME,
        "frame_id": {"type": "string"},
        "id": {"type": "string"},
        "lifetime": _DURATION,
        "frame_locked": {"type": "boolean"},
        "metadata": _array(
            _object("foxglove.KeyValuePair", {"key": {"type": "string"}, "value": {"type": "string"}})
        ),
        **{name: _array(schema) for name, schema in _PRIMITIVES.items()},
    },
)
_DELETION = _object(
    "foxglove.SceneEntityDeletion",
    {
        "timestamp": _TIME,
        "type": {"title": "foxglove.SceneEntityDeletionType", "oneOf": [{"const": 0}, {"const": 1}]},
        "id": {"type": "string"},
    },
)
_POINT = _object("point", {a: _number("[m]") for a in "xyz"})
_POINT2 = _object("point2", {a: _number("[m]") for a in "xy"})

#: schema name -> JSON schema.
SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.SceneUpdate": _object(
        "foxglove.SceneUpdate",
        {"deletions": _array(_DELETION), "entities": _array(_ENTITY)},
        "An update to the entities displayed in a 3D scene",
    ),
    "foxglove.FrameTransform": _object(
        "foxglove.FrameTransform",
        {
            "timestamp": _TIME,
            "parent_frame_id": {"type": "string"},
            "child_frame_id": {"type": "string"},
            "translation": _VECTOR3,
            "rotation": _QUATERNION,
        },
        "A transform between two reference frames in 3D space",
    ),
    "foxglove.PoseInFrame": _object(
        "foxglove.PoseInFrame",
        {"timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE},
        "A timestamped pose for an object or reference frame in 3D space",
    ),
    "vhwalkgen.TickMetrics": _object(
        "vhwalkgen.TickMetrics",
        {
            "t": _number("[s]"),
            "tick": {"type": "integer"},
            "com": _POINT,
            "com_velocity": _POINT,
            "com_reference": _POINT,
            "zmp": _POINT2,
            "support_centre": _POINT,
            "support": {"type": "string"},
            "support_yaw": _number("[rad]"),
            "com_height_over_terrain": _number("[m]"),
            "tick_ms": _number("[ms]"),
            "build_ms": _number("[ms]"),
            "solve_ms": _number("[ms]"),
            "qp_ms": _number("[ms]"),
            "iterations": {"type": "integer"},
            "max_violation": _number(),
            "objective": _number(),
            "fallback": {"type": "boolean"},
            "status": {"type": "string"},
        },
        "One control tick of a vhwalkgen run",
    ),
    "vhwalkgen.Summary": {
        "title": "vhwalkgen.Summary",
        "type": "object",
        "description": "summary.json of the run",
    },
}

#: topic -> schema name.
TOPICS = {
    "/scene/static": "foxglove.SceneUpdate",
    "/scene/now": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransform",
    "/com/pose": "foxglove.PoseInFrame",
    "/metrics": "vhwalkgen.TickMetrics",
    "/summary": "vhwalkgen.Summary",
}


def require_mcap() -> Any:
    """Import mcap's writer, or explain how to install it."""
    return require("mcap.writer", "mcap", "export")


# -- messages ------------------------------------------------------------------------------------


def _time(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _v(p: Any) -> dict[str, float]:
    return {"x": float(p[0]), "y": float(p[1]), "z": float(p[2])}


def _colour(rgb: tuple[int, int, int], a: float = 1.0) -> dict[str, float]:
    return {"r": rgb[0] / 255, "g": rgb[1] / 255, "b": rgb[2] / 255, "a": a}


def _pose(position: Any = (0.0, 0.0, 0.0), yaw: float = 0.0) -> dict[str, Any]:
    return {
        "position": _v(position),
        "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(0.5 * yaw), "w": math.cos(0.5 * yaw)},
    }


def _entity(ns: int, ident: str, **primitives: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {
        "timestamp": _time(ns),
        "frame_id": FRAME,
        "id": ident,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [],
    }
    for name in _PRIMITIVES:
        out[name] = primitives.get(name, [])
    return out


def _line(
    points: Any, rgb: tuple[int, int, int], loop: bool = False, thickness: float = 0.01
) -> dict[str, Any]:
    return {
        "type": 1 if loop else 0,
        "pose": _pose(),
        "thickness": thickness,
        "scale_invariant": False,
        "points": [_v(p) for p in np.asarray(points, dtype=float)],
        "color": _colour(rgb),
        "colors": [],
        "indices": [],
    }


def _sphere(position: Any, diameter: float, rgb: tuple[int, int, int]) -> dict[str, Any]:
    return {"pose": _pose(position), "size": _v((diameter,) * 3), "color": _colour(rgb)}


def _foot_cube(
    position: Any, yaw: float, rgb: tuple[int, int, int], height: float, alpha: float
) -> dict[str, Any]:
    length, width = FOOT_SIZE
    centre = (float(position[0]), float(position[1]), float(position[2]) + 0.5 * height)
    return {"pose": _pose(centre, yaw), "size": _v((length, width, height)), "color": _colour(rgb, alpha)}


def _static_scene(data: RunData) -> dict[str, Any]:
    from vhwalkgen.viz.viewer import COLOURS

    vertices, faces = scene.terrain_mesh(data.terrain, *scene.extent(data), spacing=0.08, max_vertices=6000)
    terrain = {
        "pose": _pose(),
        "points": [_v(p) for p in vertices.astype(float)],
        "color": _colour(COLOURS["terrain"]),
        "colors": [],
        "indices": faces.ravel().astype(int).tolist(),
    }
    regions = [
        _line(r.outline + [0.0, 0.0, 0.002], COLOURS[r.support], loop=True, thickness=0.006)
        for r in scene.support_regions(data)
    ]
    planned = [
        _line(scene.foot_outline(f.position, f.yaw), COLOURS[f.side], loop=True, thickness=0.005)
        for f in scene.planned_footholds(data.summary)
    ]
    landed = [
        _foot_cube(f.position, f.yaw, COLOURS[f.side], 0.01, 0.6) for f in scene.landed_footholds(data.log)
    ]
    arrows, texts = [], []
    for push in scene.pushes(data):
        length = float(np.linalg.norm(push.vector))
        if length == 0:
            continue
        d = push.vector / length
        # The arrow points along +x of its pose: turn +x onto d (about the axis x cross d).
        axis = np.cross([1.0, 0.0, 0.0], d)
        s, c = float(np.linalg.norm(axis)), float(d[0])
        half = 0.5 * math.atan2(s, c)
        q = axis / s * math.sin(half) if s > 1e-12 else np.zeros(3)
        pose = {
            "position": _v(push.origin),
            "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": math.cos(half)},
        }
        if s <= 1e-12 and c < 0:
            pose["orientation"] = {"x": 0.0, "y": 0.0, "z": 1.0, "w": 0.0}
        arrows.append(
            {
                "pose": pose,
                "shaft_length": 0.75 * length,
                "shaft_diameter": 0.025,
                "head_length": 0.25 * length,
                "head_diameter": 0.07,
                "color": _colour(COLOURS["push"]),
            }
        )
        texts.append(
            {
                "pose": _pose(push.origin + push.vector),
                "billboard": True,
                "font_size": 14.0,
                "scale_invariant": True,
                "color": _colour(COLOURS["push"]),
                "text": push.label,
            }
        )
    return {
        "deletions": [],
        "entities": [
            _entity(0, "terrain", triangles=[terrain]),
            _entity(0, "support_regions", lines=regions),
            _entity(0, "footholds_planned", lines=planned),
            _entity(0, "footholds_landed", cubes=landed),
            _entity(0, "pushes", arrows=arrows, texts=texts),
        ],
    }


def export_mcap(folder: Path, out: Path) -> dict[str, int]:
    """Write run ``folder`` as the MCAP file ``out`` (through a temporary file and a rename).

    Returns:
        Messages written per topic.
    """
    writer_module = require_mcap()
    from vhwalkgen.run_folder import load_run_data
    from vhwalkgen.viz.viewer import COLOURS

    data = load_run_data(folder)
    log, plans = data.log, data.plans
    counts = dict.fromkeys(TOPICS, 0)

    def write(stream: Any) -> None:
        writer = writer_module.Writer(stream, compression=writer_module.CompressionType.ZSTD)
        writer.start(profile="", library="vhwalkgen")
        schema_ids = {
            name: writer.register_schema(name=name, encoding="jsonschema", data=json.dumps(schema).encode())
            for name, schema in SCHEMAS.items()
        }
        channels = {
            topic: writer.register_channel(topic=topic, message_encoding="json", schema_id=schema_ids[name])
            for topic, name in TOPICS.items()
        }

        def put(topic: str, ns: int, message: Any) -> None:
            body = json.dumps(message, separators=(",", ":"), allow_nan=False).encode()
            writer.add_message(
                channels[topic], log_time=ns, data=body, publish_time=ns, sequence=counts[topic]
            )
            counts[topic] += 1

        writer.add_metadata("vhwalkgen", {"scenario": data.name, "ticks": str(log.size)})
        put("/summary", 0, _plain(data.summary))
        put("/scene/static", 0, _static_scene(data))
        ground = np.asarray(data.terrain.height(log["com_x"], log["com_y"]), dtype=float)
        coms = scene.points(log, "com_")
        feet = {side: scene.points(log, f"{side}_") for side in ("left", "right")}
        identity = {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}
        for i in range(log.size):
            ns = int(round(float(log["t"][i]) * 1e9))
            com = coms[i]
            zmp = (log["zmp_x"][i], log["zmp_y"][i], log["support_z"][i] + 0.003)
            spheres = [_sphere(com, 0.1, COLOURS["com"]), _sphere(zmp, 0.04, COLOURS["zmp"])]
            region = scene.region_at(data, i) + [0.0, 0.0, 0.006]
            lines = [_line(region, COLOURS["region_now"], loop=True, thickness=0.015)]
            if plans is not None and i < plans.ticks:
                lines.append(_line(np.vstack([com, plans.com[i]]), COLOURS["horizon"], thickness=0.012))
                spheres += [_sphere(p, 0.05, COLOURS["horizon"]) for p in plans.feet[i].reshape(-1, 3)]
            cubes = [_foot_cube(feet[s][i], float(log[f"{s}_yaw"][i]), COLOURS[s], 0.03, 1.0) for s in feet]
            entity = _entity(ns, "now", spheres=spheres, lines=lines, cubes=cubes)
            put("/scene/now", ns, {"deletions": [], "entities": [entity]})
            frames = {"parent_frame_id": FRAME, "child_frame_id": "com"}
            put("/tf", ns, {"timestamp": _time(ns), **frames, "translation": _v(com), "rotation": identity})
            put("/com/pose", ns, {"timestamp": _time(ns), "frame_id": FRAME, "pose": _pose(com)})
            put("/metrics", ns, _metrics(data, i, ground[i]))
        writer.finish()

    write_atomic(out, write, binary=True, field="--mcap")
    return counts


def _plain(value: Any) -> Any:
    """``value`` with non-finite numbers as strings (``"inf"``; JSON has no infinity)."""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def _metrics(data: RunData, i: int, ground: float) -> dict[str, Any]:
    log = data.log

    def point(prefix: str, axes: str = "xyz") -> dict[str, float]:
        return {a: float(log[f"{prefix}{a}"][i]) for a in axes}

    return {
        "t": float(log["t"][i]),
        "tick": i,
        "com": point("com_"),
        "com_velocity": point("com_v"),
        "com_reference": point("com_ref_"),
        "zmp": point("zmp_", "xy"),
        "support_centre": point("support_"),
        "support": str(log["support"][i]),
        "support_yaw": float(log["support_yaw"][i]),
        "com_height_over_terrain": float(log["com_z"][i] - ground),
        "tick_ms": float(log["build_ms"][i] + log["solve_ms"][i]),
        "build_ms": float(log["build_ms"][i]),
        "solve_ms": float(log["solve_ms"][i]),
        "qp_ms": float(log["qp_ms"][i]),
        "iterations": int(log["iterations"][i]),
        "max_violation": _plain(float(log["max_violation"][i])),
        "objective": _plain(float(log["objective"][i])),
        "fallback": bool(log["fallback"][i]),
        "status": str(log["status"][i]),
    }
