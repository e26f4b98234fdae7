"""Importing lumitree's results into the `lumitree` collection (blender_addon/README.md, "Import").

Everything here is transactional: a failure removes whatever the call had created, so a bad file
never leaves a half-imported object behind. Arrays go through numpy and `foreach_set`; there is
no per-point Python loop.
"""

from __future__ import annotations

import json
import math
import os
from contextlib import contextmanager
from typing import List, Optional

import bpy
import numpy as np
from mathutils import Matrix, Vector

from . import nodes
from .core.intrinsics import Intrinsics, blender_from_intrinsics
from .core.ply import LumitreePly, PlyError, PlyLight, read_lumitree_ply

COLLECTION = "lumitree"
# PLY columns that are not stored as attributes: positions become the vertices, and the uchar
# sRGB copy of the background becomes one byte-colour attribute for Solid-mode display.
_NOT_ATTRIBUTES = ("x", "y", "z", "red", "green", "blue")


class ImportFailure(Exception):
    """One line for the user's report."""


@contextmanager
def _undo_on_failure(created: List):
    try:
        yield created
    except BaseException:
        for block in reversed(created):
            _remove(block)
        raise


def _remove(block):
    for coll in (bpy.data.objects, bpy.data.meshes, bpy.data.materials, bpy.data.node_groups,
                 bpy.data.cameras, bpy.data.images, bpy.data.lights, bpy.data.collections):
        try:
            if block in coll.values():
                coll.remove(block)
                return
        except ReferenceError:
            return


def lumitree_collection(context, created: List) -> bpy.types.Collection:
    coll = bpy.data.collections.get(COLLECTION)
    if coll is None:
        coll = bpy.data.collections.new(COLLECTION)
        created.append(coll)
    if coll.name not in context.scene.collection.children:
        context.scene.collection.children.link(coll)
    return coll


def _points_mesh(name: str, positions: np.ndarray) -> bpy.types.Mesh:
    mesh = bpy.data.meshes.new(name)
    mesh.vertices.add(len(positions))
    mesh.vertices.foreach_set("co", positions.astype(np.float32).ravel())
    return mesh


def import_model(context, path: str, *, display: str = nodes.DISPLAY_DISCS,
                 size_scale: float = 1.0, name: Optional[str] = None) -> bpy.types.Object:
    """A point object with every model parameter as a named attribute and the live material."""
    try:
        ply = read_lumitree_ply(path)
        lights = ply.lights()
    except PlyError as e:
        raise ImportFailure(str(e)) from None
    if ply.count == 0:
        raise ImportFailure(f"{path}: the model has no points")
    voxel_m = ply.voxel_m
    if not np.isfinite(voxel_m) or voxel_m <= 0.0:
        raise ImportFailure(f"{path}: comment 'lumitree voxel_m' missing or not positive")
    name = name or os.path.splitext(os.path.basename(path))[0]
    created: List = []
    with _undo_on_failure(created):
        coll = lumitree_collection(context, created)
        positions = ply.positions()
        flat_tops = _has_flat_tops(ply)
        mesh = _points_mesh(name, positions)
        created.append(mesh)
        _store_attributes(mesh, ply, positions, flat_tops)
        obj = bpy.data.objects.new(name, mesh)
        created.append(obj)
        obj["lumitree_method"] = ply.method
        obj["lumitree_voxel_m"] = voxel_m
        obj["lumitree_source"] = os.path.abspath(path)
        shown = min(ply.lobe_slots(), nodes.max_material_slots(flat_tops))
        obj["lumitree_lobe_slots_shown"] = shown
        obj["lumitree_points_with_lobes_not_shown"] = _points_with_more_lobes(ply, shown)
        mat = nodes.build_live_material(f"{name} live highlights", shown, flat_tops=flat_tops)
        created.append(mat)
        mesh.materials.append(mat)
        group = nodes.build_display_group(f"{name} display", mat, 0.5 * voxel_m * size_scale,
                                          display, size_scale)
        created.append(group)
        mod = obj.modifiers.new("lumitree display", "NODES")
        mod.node_group = group
        coll.objects.link(obj)
        _import_lights(coll, obj, positions, lights, created)
    return obj


def _aimed_rotation(light: PlyLight):
    """An area or spot light's turn: its local -Z along the way it shines and, for a measured
    rectangle, its local X (Blender's Size) along the long side, as the capture's truth has it."""
    normal = Vector(light.normal).normalized()
    if light.penumbra_rectangle is None:
        return normal.to_track_quat("-Z", "Y")
    x_axis = Vector(light.penumbra_rectangle[2])
    x_axis = x_axis - x_axis.dot(normal) * normal  # in the light's plane, as the fit keeps it
    if x_axis.length < 1e-6:
        return normal.to_track_quat("-Z", "Y")
    x_axis.normalize()
    z_axis = -normal
    return Matrix((x_axis, z_axis.cross(x_axis), z_axis)).transposed().to_quaternion()


def _import_lights(coll, points: bpy.types.Object, positions: np.ndarray,
                   lights: List[PlyLight], created: List) -> None:
    """The lights the scene fit estimated, as Blender lights parented to the points, so that
    they can be judged beside the scene's own. They are markers: no energy and hidden from
    renders, since the points already carry the light they saw."""
    centre = positions.mean(axis=0)
    extent = float(np.linalg.norm(positions.max(axis=0) - positions.min(axis=0)))
    blender_type = {"point": "POINT", "directional": "SUN", "area": "AREA", "spot": "SPOT"}
    for k, light in enumerate(lights):
        data = bpy.data.lights.new(f"{points.name} light {k}", blender_type[light.kind])
        created.append(data)
        data.energy = 0.0
        towards = Vector(light.position)
        location = towards
        # The emitter as its shadows measured it, where they did; else the highlights' size.
        radius = light.penumbra_radius if light.penumbra_radius > 0.0 else light.size
        if light.kind in {"point", "spot"}:
            data.shadow_soft_size = radius
        if light.kind == "spot":
            # Blender's Size takes 1 to 180 degrees.
            data.spot_size = min(max(light.spot_angle_rad, math.radians(1.0)), math.pi)
            data.spot_blend = light.spot_blend
        elif light.kind == "area" and light.penumbra_rectangle is not None:
            data.shape = "RECTANGLE"
            data.size, data.size_y = light.penumbra_rectangle[:2]  # local X the long side
        elif light.kind == "area":
            data.shape = "DISK"
            data.size = 2.0 * radius  # Blender's is the whole diameter
        elif light.kind == "directional":
            data.angle = 2.0 * light.size  # Blender's is the whole diameter
            location = Vector(centre) + 0.5 * extent * towards
        obj = bpy.data.objects.new(data.name, data)
        created.append(obj)
        obj.location = location
        if light.kind != "point":
            # Suns, area and spot lights shine down their local -Z: a sun's +Z looks towards
            # the light, an area light's -Z along its normal, a spot's along its axis.
            obj.rotation_mode = "QUATERNION"
            obj.rotation_quaternion = (towards.to_track_quat("Z", "Y") if light.kind ==
                                       "directional" else _aimed_rotation(light))
        obj.hide_render = True
        obj["lumitree_estimated_light"] = light.kind
        obj["lumitree_size"] = light.size
        obj["lumitree_penumbra_radius"] = light.penumbra_radius
        obj.parent = points
        coll.objects.link(obj)


def report_lobes_not_shown(operator, obj) -> None:
    """Says so when the live material cannot evaluate every lobe of some points (more than Eevee's
    attribute limit allows); the attributes still hold them all."""
    hidden = obj.get("lumitree_points_with_lobes_not_shown", 0)
    if hidden:
        slots = obj["lumitree_lobe_slots_shown"]
        operator.report({"WARNING"}, f"lumitree: {hidden} points have more lobes than the live "
                                     f"material's {slots} slots (Eevee's attribute limit); the "
                                     "rest are kept as attributes only")


def _store_attributes(mesh: bpy.types.Mesh, ply: LumitreePly, positions: np.ndarray,
                      flat_tops: bool) -> None:
    for column, values in ply.columns.items():
        if column in _NOT_ATTRIBUTES:
            continue
        attr = mesh.attributes.new(column, "FLOAT", "POINT")
        attr.data.foreach_set("value", values.astype(np.float32))
    # The centre again, as an attribute: the live material needs it on every shaded spot, and
    # realised icosphere vertices no longer sit at their point's centre.
    _vector_attribute(mesh, "centre", positions)
    # The live material reads packed vectors (nodes.py): Eevee compiles at most 16 attributes
    # into a material, and bg + 2 lobes as single floats would be 17.
    _vector_attribute(mesh, nodes.PACKED_BACKGROUND, ply.vector("bg_", ("r", "g", "b")))
    _vector_attribute(mesh, nodes.PACKED_DISC, ply.discs())
    slots = ply.lobe_slots()
    for k in range(slots):
        _vector_attribute(mesh, nodes.packed_lobe_dir(k), ply.vector(f"lobe{k}_dir_"))
        _vector_attribute(mesh, nodes.packed_lobe_rgb(k), ply.vector(f"lobe{k}_", ("r", "g", "b")))
    for group in range(-(-slots // 3)):
        _packed_triple(mesh, ply, nodes.PACKED_EXPONENTS, group, "exponent", 1.0)
        if flat_tops:
            _packed_triple(mesh, ply, nodes.PACKED_FLAT_TOPS, group, "flat_top", 0.0)
    srgb = np.stack([ply.columns[c] for c in ("red", "green", "blue")], axis=1) / 255.0
    rgba = np.concatenate([srgb, np.ones((ply.count, 1))], axis=1).astype(np.float32)
    col = mesh.attributes.new("background_srgb", "BYTE_COLOR", "POINT")
    # Blender 3.4's byte colours take sRGB values in `color`; later versions name them
    # `color_srgb` and make `color` linear.
    key = "color_srgb" if hasattr(col.data[0], "color_srgb") else "color"
    col.data.foreach_set(key, rgba.ravel())


def _packed_triple(mesh, ply: LumitreePly, base: str, group: int, field: str, absent: float):
    """Slots 3 * group to 3 * group + 2 of `lobe{k}_{field}` in one vector; `absent` where a slot
    or its column does not exist."""
    values = np.full((ply.count, 3), absent, np.float32)
    for c in range(3):
        column = f"lobe{3 * group + c}_{field}"
        if column in ply.columns:
            values[:, c] = ply.columns[column]
    _vector_attribute(mesh, nodes.packed_triple(base, group), values)


def _points_with_more_lobes(ply: LumitreePly, shown: int) -> int:
    """Points with more lobes than the material's `shown` slots evaluate."""
    if "lobe_count" not in ply.columns:
        return 0
    return int(np.count_nonzero(ply.columns["lobe_count"] > shown))


def _has_flat_tops(ply: LumitreePly) -> bool:
    """Some lobe has a flat top (a global model whose light has a size)."""
    return any(np.any(ply.columns[c] > 0.0) for c in ply.columns if c.endswith("_flat_top"))


def _vector_attribute(mesh, name: str, values: np.ndarray) -> None:
    attr = mesh.attributes.new(name, "FLOAT_VECTOR", "POINT")
    attr.data.foreach_set("vector", np.ascontiguousarray(values, dtype=np.float32).ravel())


def read_transforms(dataset_dir: str) -> dict:
    path = os.path.join(dataset_dir, "transforms.json")
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as e:
        raise ImportFailure(f"{path}: cannot open: {e.strerror}") from None
    except json.JSONDecodeError as e:
        raise ImportFailure(f"{path}: not JSON: {e.msg} at line {e.lineno}") from None
    for key in ("w", "h", "fl_x", "fl_y", "cx", "cy", "frames"):
        if key not in doc:
            raise ImportFailure(f"{path}: field '{key}' missing")
    for i, f in enumerate(doc["frames"]):
        m = np.asarray(f.get("transform_matrix", []), dtype=np.float64)
        if m.shape != (4, 4) or not np.all(np.isfinite(m)):
            raise ImportFailure(f"{path}: frames[{i}].transform_matrix is not a finite 4x4")
    return doc


def frame_label(frame: dict, index: int) -> str:
    stem = os.path.splitext(os.path.basename(frame.get("file_path", str(index))))[0]
    return f"{frame.get('split', 'view')}_{stem}"


def import_cameras(context, dataset_dir: str, *, set_resolution: bool = True) -> List:
    """One camera object per frame of transforms.json, named `<split>_<file stem>`."""
    doc = read_transforms(dataset_dir)
    created: List = []
    objects = []
    with _undo_on_failure(created):
        coll = lumitree_collection(context, created)
        cams = bpy.data.collections.new("lumitree cameras")
        created.append(cams)
        coll.children.link(cams)
        for i, frame in enumerate(doc["frames"]):
            intr = Intrinsics(int(doc["w"]), int(doc["h"]), float(frame.get("fl_x", doc["fl_x"])),
                              float(frame.get("fl_y", doc["fl_y"])),
                              float(frame.get("cx", doc["cx"])), float(frame.get("cy", doc["cy"])))
            try:
                b = blender_from_intrinsics(intr)
            except ValueError as e:
                raise ImportFailure(f"{dataset_dir}/transforms.json: frames[{i}]: {e}") from None
            label = frame_label(frame, i)
            cam = bpy.data.cameras.new(label)
            created.append(cam)
            cam.sensor_fit = b.sensor_fit
            cam.sensor_width = b.sensor_width_mm
            cam.lens = b.lens_mm
            cam.shift_x = b.shift_x
            cam.shift_y = b.shift_y
            obj = bpy.data.objects.new(label, cam)
            created.append(obj)
            obj.matrix_world = _matrix(frame["transform_matrix"])
            obj["lumitree_frame"] = i
            obj["lumitree_split"] = frame.get("split", "")
            cams.objects.link(obj)
            objects.append(obj)
        if set_resolution:
            r = context.scene.render
            r.resolution_x, r.resolution_y = int(doc["w"]), int(doc["h"])
            r.resolution_percentage = 100
            r.pixel_aspect_x = r.pixel_aspect_y = 1.0
    return objects


def _matrix(rows):
    from mathutils import Matrix
    return Matrix([list(map(float, r)) for r in rows])


def frame_exr_path(dataset_dir: str, frame: dict) -> str:
    """The EXR of a frame of transforms.json (`file_path` may omit the extension)."""
    path = os.path.join(dataset_dir, frame["file_path"])
    return path if os.path.splitext(path)[1] else path + ".exr"


def import_samples(context, dataset_dir: str, *, stride: int, max_views: int) -> bpy.types.Object:
    """The train views' surface pixels, every `stride`-th in x and y, as one coloured point
    object (`colour` holds the linear sample colour)."""
    from .core import exr_image, samples
    doc = read_transforms(dataset_dir)
    train = [f for f in doc["frames"] if f.get("split") == "train"]
    if not train:
        raise ImportFailure(f"{dataset_dir}/transforms.json: no frame with split 'train'")
    pick = np.unique(np.linspace(0, len(train) - 1, min(max_views, len(train))).round().astype(int))
    positions, colours = [], []
    for k in pick:
        path = frame_exr_path(dataset_dir, train[k])
        try:
            ch = exr_image.read_channels(path)
            depth = exr_image.find(ch, "Depth.Z", path)
            rgba = np.stack([exr_image.find(ch, "Combined." + c, path) for c in "RGBA"], axis=2)
        except exr_image.ExrError as e:
            raise ImportFailure(str(e)) from None
        p, c = samples.subsampled(doc, train[k], depth, rgba, stride)
        positions.append(p)
        colours.append(c)
    positions = np.concatenate(positions)
    colours = np.concatenate(colours)
    created: List = []
    with _undo_on_failure(created):
        coll = lumitree_collection(context, created)
        mesh = _points_mesh("raw samples", positions)
        created.append(mesh)
        attr = mesh.attributes.new("colour", "FLOAT_COLOR", "POINT")
        rgba = np.concatenate([colours, np.ones((len(colours), 1), np.float32)], axis=1)
        attr.data.foreach_set("color", rgba.ravel())
        obj = bpy.data.objects.new("raw samples", mesh)
        created.append(obj)
        obj["lumitree_views"] = len(pick)
        obj["lumitree_stride"] = stride
        coll.objects.link(obj)
    return obj
