"""Writing lumitree-style PLYs for tests (the exporter's layout: x y z, red green blue, floats)."""
import numpy as np

LOBE_FIELDS = ("dir_x", "dir_y", "dir_z", "r", "g", "b", "exponent")


def lobe_columns(slots):
    return ["lobe_count"] + [f"lobe{k}_{f}" for k in range(slots) for f in LOBE_FIELDS]


def write(path, positions, background, floats=None, *, method="phong", voxel_m=0.05,
          truncate_bytes=0, normals=None, radius=None, comments=()):
    """floats: {name: (N,) array} after bg_r/g/b, in insertion order. Surfels face +Z with half
    the voxel as radius unless `normals` (N, 3) or `radius` (N,) say otherwise."""
    n = len(positions)
    floats = dict(floats or {})
    names = ["nx", "ny", "nz", "radius", "bg_r", "bg_g", "bg_b"] + list(floats)
    cols = [("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("red", "u1"), ("green", "u1"),
            ("blue", "u1")] + [(c, "<f4") for c in names]
    table = np.zeros(n, dtype=np.dtype(cols))
    for i, a in enumerate("xyz"):
        table[a] = positions[:, i]
    srgb = np.clip(background, 0, 1) ** (1 / 2.2) * 255
    for i, a in enumerate(("red", "green", "blue")):
        table[a] = srgb[:, i].round()
    normals = np.tile([0.0, 0.0, 1.0], (n, 1)) if normals is None else normals
    for i, a in enumerate(("nx", "ny", "nz")):
        table[a] = normals[:, i]
    table["radius"] = 0.5 * voxel_m if radius is None else radius
    for i, a in enumerate(("bg_r", "bg_g", "bg_b")):
        table[a] = background[:, i]
    for name, values in floats.items():
        table[name] = values
    header = ["ply", "format binary_little_endian 1.0", "comment lumitree model export",
              f"comment lumitree method {method}", f"comment lumitree voxel_m {voxel_m}"]
    header += [f"comment {c}" for c in comments] + [f"element vertex {n}"]
    header += [f"property {'uchar' if t == 'u1' else 'float'} {c}" for c, t in cols]
    header += ["end_header"]
    body = table.tobytes()
    with open(path, "wb") as f:
        f.write(("\n".join(header) + "\n").encode("ascii"))
        f.write(body[:len(body) - truncate_bytes] if truncate_bytes else body)
    return table
