"""Rendering a ring dataset with Cycles (the bpy side of README.md, "Dataset").

`capture_steps` is a generator so the same code drives the headless entry point (which just runs
it) and the modal operator (which advances it one view per timer tick and shows progress).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from typing import Dict, Iterator, List, Optional, Sequence, Tuple

import bpy
from mathutils import Matrix, Vector

from .core import effects as fx
from .core import metadata
from .core.exr_header import cycles_total_seconds
from .core.intrinsics import check_pixel_aspect, intrinsics_from_blender
from .core.rings import RingSettings, framing_radius, ring_poses, subject_bounds, held_out_poses


class CaptureError(Exception):
    """An expected failure with a one-line message for the user."""


@dataclass
class CaptureSettings:
    ring: RingSettings = field(default_factory=RingSettings)
    resolution: int = 256          # square images, pixels
    samples: int = 64              # Cycles samples per pixel
    lens_mm: float = 50.0          # capture camera focal length
    sensor_mm: float = 36.0        # capture camera sensor width (fit: AUTO)
    radius_m: Optional[float] = None                       # None: from the scene bounds
    target: Optional[Tuple[float, float, float]] = None   # None: from the scene bounds
    effects: Optional[Sequence[str]] = None                # None: the scene's declared effects
    overwrite: bool = False
    # (I, N): render only share I of N, 1-based: the views whose index n has n % N == I - 1.
    # `lumitree dataset merge` joins the N shards into the dataset one capture would write.
    shard: Tuple[int, int] = (1, 1)

    def check(self) -> List[str]:
        errors = self.ring.check()
        if self.resolution <= 0:
            errors.append(f"resolution must be a positive number of pixels (got {self.resolution})")
        if self.samples <= 0:
            errors.append(f"samples must be positive (got {self.samples})")
        if self.radius_m is not None and not (math.isfinite(self.radius_m) and self.radius_m > 0):
            errors.append(f"radius must be a positive distance in metres (got {self.radius_m})")
        index, count = self.shard
        views = self.ring.rings * self.ring.per_ring + self.ring.test_views
        if not (1 <= count <= max(1, views) and 1 <= index <= count):
            errors.append(f"shard must be I/N with 1 <= I <= N <= {views} views "
                          f"(got {index}/{count})")
        return errors


# Channel suffixes of the multilayer EXR, as the native loader looks them up.
CHANNELS = {
    "color": "Combined.R/G/B",
    "alpha": "Combined.A",
    "depth": "Depth.Z",
    "position": "Position.X/Y/Z",
    "normal": "Normal.X/Y/Z",
    "glossy_direct": "GlossDir.R/G/B",
    "glossy_indirect": "GlossInd.R/G/B",
}

CAMERA_NAME = "lumitree_capture_camera"


def scene_effects(scene) -> List[str]:
    """The effects a scene declares: its custom property `lumitree_effects` (a comma-separated
    string or a list), or DEFAULT_EFFECTS."""
    declared = scene.get("lumitree_effects")
    if declared is None:
        return list(fx.DEFAULT_EFFECTS)
    if isinstance(declared, str):
        return [e for e in declared.split(",")]
    return [str(e) for e in declared]


def _world_box(obj) -> Tuple[Tuple[float, ...], Tuple[float, ...]]:
    corners = [obj.matrix_world @ Vector(c) for c in obj.bound_box]
    return (tuple(min(c[i] for c in corners) for i in range(3)),
            tuple(max(c[i] for c in corners) for i in range(3)))


def _renderable_meshes(scene):
    return [o for o in scene.objects
            if o.type in {"MESH", "CURVE", "SURFACE", "META", "FONT"} and not o.hide_render]


def _principled(material):
    if material is None or not material.use_nodes or material.node_tree is None:
        return None
    for node in material.node_tree.nodes:
        if node.type == "BSDF_PRINCIPLED":
            return node
    return None


def _diffuse(material):
    if material is None or not material.use_nodes or material.node_tree is None:
        return None
    for node in material.node_tree.nodes:
        if node.type == "BSDF_DIFFUSE":
            return node
    return None


def _input(node, *names):
    for name in names:  # Blender 4.0 renamed "Specular" to "Specular IOR Level"
        if name in node.inputs:
            return node.inputs[name].default_value
    return None


def _light_truth(obj) -> Dict[str, object]:
    """One light as Blender has it: its type, where it is, its power and colour, and the size
    that shapes its highlight (radius, cone, rectangle or disc, angular diameter)."""
    light = obj.data
    entry = {
        "name": obj.name,
        "type": light.type,
        "position": list(obj.matrix_world.translation),
        "energy_w": float(light.energy),
        "color": list(light.color),
    }
    if light.type in {"POINT", "SPOT"}:
        entry["radius_m"] = float(light.shadow_soft_size)
    if light.type == "SPOT":
        entry["spot_angle_rad"] = float(light.spot_size)  # the whole cone
        entry["spot_blend"] = float(light.spot_blend)
    if light.type == "AREA":
        scale = obj.matrix_world.to_scale()
        rect = light.shape in {"RECTANGLE", "ELLIPSE"}
        entry["shape"] = light.shape
        entry["size_m"] = [float(light.size * scale.x),
                           float((light.size_y if rect else light.size) * scale.y)]
        # The way of size_m's first side: the light's local X axis.
        x_axis = obj.matrix_world.to_3x3() @ Vector((1.0, 0.0, 0.0))
        entry["x_axis"] = list(x_axis.normalized())
    if light.type == "SUN":
        entry["angular_diameter_rad"] = float(light.angle)
    if light.type in {"SUN", "SPOT", "AREA"}:
        # Lights shine down their local -Z axis.
        d = obj.matrix_world.to_3x3() @ Vector((0.0, 0.0, -1.0))
        entry["direction"] = list(d.normalized())
    return entry


def _base_colour(node, *names):
    """The colour socket's value, or None where a texture (any link) drives it."""
    for name in names:
        if name in node.inputs:
            socket = node.inputs[name]
            return None if socket.is_linked else list(socket.default_value)[:3]
    return None


def _material_truth(mat) -> Optional[Dict[str, object]]:
    node = _principled(mat)
    if node is None:
        diffuse = _diffuse(mat)
        if diffuse is None:
            return None
        return {"type": "diffuse", "base_color": _base_colour(diffuse, "Color"),
                "base_color_textured": diffuse.inputs["Color"].is_linked,
                "roughness": float(diffuse.inputs["Roughness"].default_value), "specular": 0.0}
    roughness = float(_input(node, "Roughness"))
    # GGX with alpha = roughness^2; the Phong lobe of the same half-maximum width has
    # n ~ 0.84 / alpha^2 (native/README.md, "Numerics"). Roughness 0 would be a mirror: capped.
    alpha = max(roughness * roughness, 1e-3)
    return {
        "type": "principled",
        # null where a texture drives it: its unlinked default (0.8 grey) is not what renders.
        "base_color": _base_colour(node, "Base Color"),
        "base_color_textured": node.inputs["Base Color"].is_linked,
        "roughness": roughness,
        "specular": float(_input(node, "Specular", "Specular IOR Level")),
        "metallic": float(_input(node, "Metallic")),
        "phong_exponent_equivalent": 0.84 / (alpha * alpha),
    }


def scene_truth(scene) -> Dict[str, object]:
    """Lights and materials as authored: used by evaluation and tests, never fitting."""
    lights = [_light_truth(obj) for obj in scene.objects
              if obj.type == "LIGHT" and not obj.hide_render]
    materials = {}
    objects = {}
    for obj in _renderable_meshes(scene):
        names = []
        for slot in obj.material_slots:
            mat = slot.material
            if mat is None:
                continue
            names.append(mat.name)
            if mat.name not in materials:
                entry = _material_truth(mat)
                if entry is not None:
                    materials[mat.name] = entry
        objects[obj.name] = {"materials": names}
    return {"lights": lights, "materials": materials, "objects": objects}


class _Restore:
    """Remembers attributes before we change them, so the user's scene is left as it was."""

    def __init__(self):
        self._saved = []

    def set(self, owner, attr, value):
        self._saved.append((owner, attr, getattr(owner, attr)))
        setattr(owner, attr, value)

    def restore(self):
        for owner, attr, value in reversed(self._saved):
            try:
                setattr(owner, attr, value)
            except (AttributeError, TypeError, ReferenceError):
                pass
        self._saved.clear()


def _configure_render(scene, settings: CaptureSettings, paths: fx.LightPaths, r: _Restore):
    render = scene.render
    r.set(render, "engine", "CYCLES")
    cy = scene.cycles
    r.set(cy, "device", "CPU")
    r.set(cy, "samples", settings.samples)
    r.set(cy, "use_adaptive_sampling", False)  # exactly `samples` per pixel, as recorded
    r.set(cy, "use_denoising", False)          # Debian's Blender has no OpenImageDenoise
    r.set(cy, "blur_glossy", 0.0)
    r.set(cy, "sample_clamp_direct", 0.0)
    r.set(cy, "sample_clamp_indirect", 0.0)
    # The smallest pixel filter: every sample, and so the colour, sits at the pixel centre, where
    # the (first-sample, not anti-aliased) depth was taken. Colour and depth then describe the
    # same surface point, and unprojection needs no sub-pixel guess.
    r.set(cy, "filter_width", 0.01)
    for name in ("max_bounces", "diffuse_bounces", "glossy_bounces", "transmission_bounces",
                 "volume_bounces", "transparent_max_bounces", "caustics_reflective",
                 "caustics_refractive"):
        r.set(cy, name, getattr(paths, name))
    r.set(render, "film_transparent", True)
    r.set(render, "resolution_x", settings.resolution)
    r.set(render, "resolution_y", settings.resolution)
    r.set(render, "resolution_percentage", 100)
    r.set(render, "use_persistent_data", True)  # keep the BVH between views
    r.set(render, "use_compositing", False)
    r.set(render, "use_sequencer", False)
    img = render.image_settings
    r.set(img, "file_format", "OPEN_EXR_MULTILAYER")
    r.set(img, "color_depth", "32")
    r.set(img, "exr_codec", "ZIP")
    vs = scene.view_settings
    r.set(vs, "view_transform", "Standard")
    r.set(vs, "look", "None")
    r.set(vs, "exposure", 0.0)
    r.set(vs, "gamma", 1.0)
    for obj in scene.objects:
        if obj.type == "LIGHT":
            light = obj.data
            if hasattr(light, "use_shadow"):
                r.set(light, "use_shadow", paths.cast_shadows)
            if hasattr(light, "cycles") and hasattr(light.cycles, "cast_shadow"):
                r.set(light.cycles, "cast_shadow", paths.cast_shadows)
    view_layer = scene.view_layers[0]
    for attr in ("use_pass_combined", "use_pass_z", "use_pass_position", "use_pass_normal"):
        r.set(view_layer, attr, True)
    return view_layer


def _make_camera(scene, settings: CaptureSettings, r: _Restore):
    data = bpy.data.cameras.new(CAMERA_NAME)
    data.lens = settings.lens_mm
    data.sensor_width = settings.sensor_mm
    data.sensor_fit = "AUTO"
    data.shift_x = data.shift_y = 0.0
    data.clip_start = 1e-3
    data.clip_end = 1e6
    cam = bpy.data.objects.new(CAMERA_NAME, data)
    # Posed by location and quaternion (_pose_camera), never through matrix_world.
    cam.rotation_mode = "QUATERNION"
    scene.collection.objects.link(cam)
    r.set(scene, "camera", cam)
    return cam


def _prepare_output(out_dir: str, overwrite: bool) -> str:
    """Checks the destination and makes a hidden temporary folder beside it; the dataset appears
    under its name only once complete (rename), so a failed capture never looks finished."""
    out_dir = os.path.abspath(out_dir)
    if os.path.exists(out_dir):
        if not os.path.isdir(out_dir):
            raise CaptureError(f"{out_dir}: exists and is not a folder")
        if os.listdir(out_dir) and not overwrite:
            raise CaptureError(f"{out_dir}: folder exists and is not empty (use --overwrite)")
    parent = os.path.dirname(out_dir)
    try:
        os.makedirs(parent, exist_ok=True)
        return tempfile.mkdtemp(prefix="." + os.path.basename(out_dir) + ".partial-", dir=parent)
    except OSError as e:
        raise CaptureError(f"{out_dir}: cannot write the dataset here ({e.strerror})") from None


def _publish(tmp_dir: str, out_dir: str):
    out_dir = os.path.abspath(out_dir)
    old = None
    if os.path.exists(out_dir):
        old = out_dir + f".old-{os.getpid()}"
        os.rename(out_dir, old)
    os.rename(tmp_dir, out_dir)
    if old:
        shutil.rmtree(old, ignore_errors=True)


@dataclass
class _Plan:
    """What a capture renders, decided before any view: effects, light paths, cameras."""
    effects: List[str]
    paths: object  # fx.LightPaths
    intr: object  # core.intrinsics.Intrinsics
    target: Tuple[float, float, float]
    radius: float
    bounds: Tuple[Sequence[float], Sequence[float]]
    poses: list
    shard: Tuple[int, int]  # (I, N): this capture renders share I of N


def _plan(scene, settings: CaptureSettings) -> _Plan:
    """Checks the settings and the scene, then places the rings of cameras about the subject."""
    problems = settings.check()
    if problems:
        raise CaptureError("; ".join(problems))
    check_pixel_aspect(scene.render.pixel_aspect_x, scene.render.pixel_aspect_y)
    boxes = [_world_box(o) for o in _renderable_meshes(scene)]
    if not boxes:
        raise CaptureError(f"scene {scene.name!r} is empty: it has no renderable object")
    try:
        effects = fx.normalise_effects(settings.effects if settings.effects is not None
                                       else scene_effects(scene))
    except ValueError as e:
        raise CaptureError(str(e)) from None
    intr = intrinsics_from_blender(settings.lens_mm, settings.sensor_mm, settings.sensor_mm,
                                   "AUTO", settings.resolution, settings.resolution)
    lo, hi = subject_bounds(boxes)
    target, radius = framing_radius(lo, hi, min(intr.camera_angle_x, intr.camera_angle_y))
    if settings.target is not None:
        target = tuple(settings.target)
    if settings.radius_m is not None:
        radius = settings.radius_m
    poses = (ring_poses(settings.ring, target, radius)
             + held_out_poses(settings.ring, target, radius))
    return _Plan(effects, fx.light_paths_for(effects), intr, target, radius, (lo, hi), poses,
                 tuple(settings.shard))


def _pose_camera(cam, pose) -> None:
    """Places the camera from the pose alone. Setting matrix_world would decompose the matrix into
    a rotation made "compatible" with the camera's previous one, so a view's exact matrix would
    depend on the views rendered before it; this way a shard renders each view from the same
    camera matrix as the whole capture does."""
    m = Matrix(pose.cam_to_world)
    location, rotation, _ = m.decompose()
    cam.location = location
    cam.rotation_quaternion = rotation
    cam.scale = (1.0, 1.0, 1.0)


def _render_views(scene, plan: _Plan, tmp_dir: str, view_layer, cam):
    """Renders every pose into tmp_dir, yielding progress; returns the frames and the timing."""
    frames = []
    counters = {"train": 0, "test": 0}
    render_seconds = cycles_seconds = 0.0
    shard_index, shard_count = plan.shard
    share = [n for n in range(len(plan.poses)) if n % shard_count == shard_index - 1]
    for n, pose in enumerate(plan.poses):
        # Names and seeds follow the view's place among all views, so a shard's views are the
        # ones the whole capture would render.
        index = counters[pose.split]
        counters[pose.split] += 1
        if n % shard_count != shard_index - 1:
            continue
        rel = f"{pose.split}/{index:03d}.exr"
        _pose_camera(cam, pose)
        glossy = pose.split == "test"  # the highlight mask (README.md, "Metrics")
        view_layer.use_pass_glossy_direct = glossy
        view_layer.use_pass_glossy_indirect = glossy
        scene.cycles.seed = n  # decorrelate the noise between views
        scene.render.filepath = os.path.join(tmp_dir, rel)
        t0 = time.perf_counter()
        result = bpy.ops.render.render(write_still=True)
        dt = time.perf_counter() - t0
        if "FINISHED" not in result or not os.path.isfile(scene.render.filepath):
            raise CaptureError(f"{rel}: Cycles did not write the view")
        render_seconds += dt
        cycles_seconds += cycles_total_seconds(scene.render.filepath)
        if "sensor_8bit" in plan.effects:
            _apply_sensor_8bit(scene.render.filepath)
        entry = metadata.frame_entry(n, pose, rel)
        entry["render_seconds"] = dt
        frames.append(entry)
        yield len(frames), len(share), f"rendered {rel} in {dt:.2f} s"
    return frames, {"render_seconds": render_seconds,  # wall time inside bpy.ops.render.render
                    "cycles_seconds": cycles_seconds}  # Cycles' own total_time, summed


def _write_transforms(scene, settings: CaptureSettings, plan: _Plan, frames, timing,
                      tmp_dir: str) -> None:
    """transforms.json of the capture, checked against the dataset schema before it is written."""
    lo, hi = plan.bounds
    ring_info = {
        "rings": settings.ring.rings,
        "per_ring": settings.ring.per_ring,
        "elevation_min_deg": settings.ring.elevation_min_deg,
        "elevation_max_deg": settings.ring.elevation_max_deg,
        "stagger_deg": settings.ring.stagger,
        "test_views": settings.ring.test_views,
        "target": list(plan.target),
        "radius": plan.radius,
        "subject_bounds": {"min": list(lo), "max": list(hi)},
    }
    bias = {"glossy_blur": 0.0, "clamp_direct": 0.0, "clamp_indirect": 0.0,
            "denoising": False, "adaptive_sampling": False,
            "pixel_filter_width_px": 0.01, "view_transform": "Standard"}
    doc = metadata.build_transforms(
        plan.intr, frames, blender_version=bpy.app.version_string, engine="CYCLES",
        samples=settings.samples, effects=plan.effects, light_paths=plan.paths.as_dict(),
        render_bias=bias, truth=scene_truth(scene), ring=ring_info, channels=CHANNELS)
    doc["lumitree"]["timing"] = timing
    if plan.shard[1] > 1:
        doc["lumitree"]["shard"] = {"index": plan.shard[0], "count": plan.shard[1],
                                    "views": len(plan.poses)}
    errors = metadata.validate_transforms(doc)
    if errors:  # a bug on our side: the writer and the schema disagree
        raise CaptureError("transforms.json: " + "; ".join(errors))
    with open(os.path.join(tmp_dir, "transforms.json"), "w") as f:
        json.dump(doc, f, indent=1)


def capture_steps(scene, out_dir: str, settings: CaptureSettings) -> Iterator[Tuple[int, int, str]]:
    """Renders the dataset; yields (views done, views total, message) after each view.

    Raises CaptureError with a one-line message for every expected failure. On failure nothing is
    left under `out_dir`'s name, and the scene's settings are restored either way."""
    plan = _plan(scene, settings)
    tmp_dir = _prepare_output(out_dir, settings.overwrite)
    restore = _Restore()
    cam = None
    t_start = time.perf_counter()
    try:
        view_layer = _configure_render(scene, settings, plan.paths, restore)
        cam = _make_camera(scene, settings, restore)
        frames, timing = yield from _render_views(scene, plan, tmp_dir, view_layer, cam)
        timing["capture_seconds"] = time.perf_counter() - t_start
        _write_transforms(scene, settings, plan, frames, timing, tmp_dir)
        _publish(tmp_dir, out_dir)
        tmp_dir = None
    finally:
        restore.restore()
        if cam is not None:
            data = cam.data
            bpy.data.objects.remove(cam)
            bpy.data.cameras.remove(data)
        if tmp_dir is not None:
            shutil.rmtree(tmp_dir, ignore_errors=True)


def _apply_sensor_8bit(exr_path: str) -> None:
    """Rewrites the Combined colour of a rendered EXR as an 8-bit sensor would have recorded it
    (core/effects.py: quantise_8bit_srgb); alpha, depth and the other passes are kept. Needs
    OpenImageIO's Python module (Debian: python3-openimageio), which Blender's system Python
    sees on Debian; elsewhere the capture fails with one line saying so."""
    try:
        import numpy as np
        import OpenImageIO as oiio
    except ImportError:
        raise CaptureError("the sensor_8bit effect needs numpy and OpenImageIO's Python module "
                           "(python3-numpy, python3-openimageio) in Blender's Python") from None
    inp = oiio.ImageInput.open(exr_path)
    if inp is None:
        raise CaptureError(f"{exr_path}: cannot read for sensor_8bit ({oiio.geterror()})")
    spec = inp.spec()
    pixels = inp.read_image("float")
    inp.close()
    for i, name in enumerate(spec.channelnames):
        if name.endswith((".Combined.R", ".Combined.G", ".Combined.B")):
            pixels[:, :, i] = fx.quantise_8bit_srgb(pixels[:, :, i]).astype(np.float32)
    tmp = exr_path + ".8bit.exr"
    out = oiio.ImageOutput.create(tmp)
    out_spec = oiio.ImageSpec(spec)
    out_spec.set_format("float")
    if not out.open(tmp, out_spec) or not out.write_image(pixels) or not out.close():
        raise CaptureError(f"{exr_path}: cannot write for sensor_8bit ({out.geterror()})")
    os.replace(tmp, exr_path)
