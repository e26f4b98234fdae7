"""Reading the PLY that `lumitree export` writes (README, "Point export"), with numpy only.

The file is binary little-endian with one `vertex` element: `x y z` (float, metres, world frame),
`red green blue` (uchar, sRGB background) and one float per model parameter. Anything else is
refused with a PlyError that names the file and what is wrong, so the importer never builds a
half-made object from a file it does not understand.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

# PLY scalar type names (both spellings) -> little-endian numpy dtypes.
_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1",
    "short": "<i2", "int16": "<i2", "ushort": "<u2", "uint16": "<u2",
    "int": "<i4", "int32": "<i4", "uint": "<u4", "uint32": "<u4",
    "float": "<f4", "float32": "<f4", "double": "<f8", "float64": "<f8",
}

# A lumitree export always carries these, in this order, before its model parameters.
# The surfel (nx ny nz: its unit normal, radius: the disc that covers it, metres) and the linear
# background colour follow the position and the sRGB colour in every export.
REQUIRED = ("x", "y", "z", "red", "green", "blue", "nx", "ny", "nz", "radius", "bg_r", "bg_g",
            "bg_b")

_MAX_HEADER_BYTES = 1 << 16


class PlyError(ValueError):
    """A PLY that is not a complete lumitree export; the message names the file and the field."""


@dataclass
class PlyLight:
    """One light the scene fit estimated: a point light (`position`, metres, world; `size` its
    radius, metres), a directional one (`position` holds the unit direction towards it; `size`
    its angular radius, radians), an area light (`position`; `normal`, the unit direction it
    shines along; `size` the radius of its disc, metres) or a spot light (`position`; `normal`,
    its unit axis; `size` its radius, metres; `spot_angle_rad` the whole cone's angle and
    `spot_blend` its blend, as Blender's spot light has them). Where the light's shadows
    measured its emitter (the `lumitree penumbra` comment after its own), `penumbra_radius` is
    that disc's radius, metres, and an area light's `penumbra_rectangle` its sides (long, short,
    metres) and the long side's unit direction."""
    kind: str                       # "point", "directional", "area" or "spot"
    position: Tuple[float, float, float]
    size: float
    normal: Optional[Tuple[float, float, float]] = None  # area and spot lights
    spot_angle_rad: float = 0.0
    spot_blend: float = 0.0
    penumbra_radius: float = 0.0    # 0: not measured
    penumbra_rectangle: Optional[Tuple[float, float, Tuple[float, float, float]]] = None


@dataclass
class LumitreePly:
    path: str
    count: int
    columns: Dict[str, np.ndarray]           # property name -> (count,) array, file order
    comments: List[str] = field(default_factory=list)

    @property
    def method(self) -> str:
        return self._comment_value("lumitree method", "unknown")

    @property
    def voxel_m(self) -> float:
        try:
            return float(self._comment_value("lumitree voxel_m", "nan"))
        except ValueError:
            return float("nan")

    def _comment_value(self, key: str, default: str) -> str:
        for c in self.comments:
            if c.startswith(key + " "):
                return c[len(key) + 1:].strip()
        return default

    def lights(self) -> List[PlyLight]:
        """The `lumitree light` comments, in order, each with the `lumitree penumbra` comment
        that may follow it; a malformed one is a PlyError naming it."""
        out: List[PlyLight] = []
        for c in self.comments:
            if c.startswith("lumitree light "):
                out.append(self._light(c))
            elif c.startswith("lumitree penumbra "):
                self._penumbra(c, out[-1] if out else None)
        return out

    def _penumbra(self, comment: str, light: Optional[PlyLight]) -> None:
        """Sets `light`'s measured emitter from 'lumitree penumbra RADIUS [LONG SHORT AX AY AZ]'."""
        try:
            values = [float(w) for w in comment.split()[2:]]
        except ValueError:
            values = []
        rectangle = len(values) == 6
        valid = (light is not None and light.kind != "directional" and len(values) in (1, 6)
                 and all(np.isfinite(values)) and values[0] > 0.0)
        if valid and rectangle:
            valid = (light.kind == "area" and 0.0 < values[2] <= values[1]
                     and abs(np.linalg.norm(values[3:6]) - 1.0) <= 1e-3)
        if not valid:
            raise PlyError(f"{self.path}: comment '{comment}': expected 'lumitree penumbra RADIUS' "
                           "after a point, area or spot light's comment, or 'lumitree penumbra "
                           "RADIUS LONG SHORT AX AY AZ' after an area light's, with RADIUS > 0, "
                           "0 < SHORT <= LONG and a unit axis")
        light.penumbra_radius = values[0]
        if rectangle:
            light.penumbra_rectangle = (values[1], values[2], tuple(values[3:6]))

    def _light(self, comment: str) -> PlyLight:
        words = comment.split()[2:]
        try:
            values = [float(w) for w in words[1:]]
        except ValueError:
            values = []
        kind = words[0] if words else ""
        numbers = {"point": 4, "directional": 4, "area": 7, "spot": 9}.get(kind)
        if (numbers is None or len(values) != numbers or not all(np.isfinite(values))
                or values[6 if kind == "spot" else -1] < 0.0
                or (kind == "spot" and not (0.0 < values[7] <= np.pi and 0.0 <= values[8] <= 1.0))):
            raise PlyError(f"{self.path}: comment '{comment}': expected 'lumitree light "
                           "point|directional X Y Z SIZE', 'lumitree light area X Y Z NX NY NZ "
                           "SIZE' or 'lumitree light spot X Y Z DX DY DZ SIZE ANGLE BLEND' with "
                           "finite numbers, SIZE >= 0, 0 < ANGLE <= pi and 0 <= BLEND <= 1")
        xyz = tuple(values[:3])
        unit = xyz if kind == "directional" else tuple(values[3:6])
        if kind != "point" and abs(np.linalg.norm(unit) - 1.0) > 1e-3:
            raise PlyError(f"{self.path}: comment '{comment}': a direction must be a unit vector")
        if kind == "spot":
            return PlyLight(kind, xyz, values[6], unit, values[7], values[8])
        return PlyLight(kind, xyz, values[-1], unit if kind == "area" else None)

    def lobe_slots(self) -> int:
        """How many `lobe{k}_*` slots the file has (0 for models without Phong lobes)."""
        k = 0
        while f"lobe{k}_exponent" in self.columns:
            k += 1
        return k

    def discs(self) -> np.ndarray:
        """(N, 3): each surfel's unit normal times its disc radius (metres)."""
        return self.vector("n") * self.columns["radius"][:, None]

    def positions(self) -> np.ndarray:
        return np.stack([self.columns[a] for a in ("x", "y", "z")], axis=1).astype(np.float32)

    def vector(self, prefix: str, names=("x", "y", "z")) -> np.ndarray:
        return np.stack([self.columns[prefix + n] for n in names], axis=1).astype(np.float32)


def read_header(path: str, f) -> tuple:
    """(properties [(name, dtype)], vertex count, comments, header length in bytes)."""
    head = f.read(_MAX_HEADER_BYTES)
    end = head.find(b"end_header\n")
    if not head.startswith(b"ply\n"):
        raise PlyError(f"{path}: not a PLY file (no 'ply' magic line)")
    if end < 0:
        raise PlyError(f"{path}: PLY header has no 'end_header' line in its first 64 KiB")
    header_len = end + len(b"end_header\n")
    lines = head[:end].decode("ascii", errors="replace").splitlines()[1:]
    props, comments, count, element, fmt = [], [], None, None, None
    for line in lines:
        words = line.split()
        if not words:
            continue
        if words[0] == "format":
            fmt = words[1] if len(words) > 1 else ""
        elif words[0] == "comment":
            comments.append(line[len("comment "):].strip())
        elif words[0] == "element":
            if element is not None:
                raise PlyError(f"{path}: element '{words[1]}': a lumitree export has only 'vertex'")
            element = words[1] if len(words) > 1 else ""
            if element != "vertex" or len(words) != 3 or not words[2].isdigit():
                raise PlyError(f"{path}: element line '{line}': expected 'element vertex N'")
            count = int(words[2])
        elif words[0] == "property":
            if len(words) != 3 or words[1] not in _TYPES:
                raise PlyError(f"{path}: property line '{line}': expected a scalar property")
            props.append((words[2], _TYPES[words[1]]))
    if fmt != "binary_little_endian":
        raise PlyError(f"{path}: format '{fmt}': lumitree exports are binary_little_endian")
    if count is None:
        raise PlyError(f"{path}: no 'element vertex' line")
    names = [n for n, _ in props]
    for i, req in enumerate(REQUIRED):
        if i >= len(names) or names[i] != req:
            raise PlyError(f"{path}: property '{req}' missing or out of place: not a lumitree "
                           f"export (properties: {' '.join(names[:16])})")
    if len(set(names)) != len(names):
        raise PlyError(f"{path}: duplicate property names")
    return props, count, comments, header_len


def read_lumitree_ply(path: str) -> LumitreePly:
    path = os.fspath(path)
    try:
        f = open(path, "rb")
    except OSError as e:
        raise PlyError(f"{path}: cannot open: {e.strerror}") from None
    with f:
        props, count, comments, header_len = read_header(path, f)
        dtype = np.dtype([(n, t) for n, t in props])
        f.seek(header_len)
        body = f.read()
    need = dtype.itemsize * count
    if len(body) < need:
        raise PlyError(f"{path}: truncated: vertex data has {len(body)} bytes, the header "
                       f"promises {count} points x {dtype.itemsize} bytes = {need}")
    if len(body) > need:
        raise PlyError(f"{path}: {len(body) - need} bytes after the last vertex")
    table = np.frombuffer(body, dtype=dtype, count=count)
    columns = {n: np.ascontiguousarray(table[n]) for n, _ in props}
    for n, col in columns.items():
        if col.dtype.kind == "f" and not np.all(np.isfinite(col)):
            raise PlyError(f"{path}: property '{n}' has a NaN or Inf value")
    return LumitreePly(path=path, count=count, columns=columns, comments=comments)
