"""The live-highlight material and the point display node group (blender_addon/README.md,
"Import").

The material evaluates the same model as `lumitree render` (native/appearance/phong_lobe.h):

    colour(view) = background
                   + sum_k lobe_k.rgb * max(cos(max(theta_k - flat_k, 0)), 0) ^ lobe_k.exponent,
    theta_k = acos(dot(lobe_k.dir, v))

flat_k is a lobe's flat top (the PLY's `lobe{k}_flat_top`, radians; native/appearance/
specular_lobe.h): where a global model's light has a size, a sharp lobe shows its disc, flat at
the peak. Without flat tops (every per-point model) the material skips the acos and evaluates
max(dot(lobe_k.dir, v), 0) ^ lobe_k.exponent directly.

where v is the unit direction from the point's centre (not the shaded spot on its sphere) towards
the viewer, as the native renderer takes it per leaf: the camera sits at P + Incoming * View
Distance (Geometry and Camera Data nodes, in Eevee and in Cycles), and v = normalize(camera -
centre), with the centre stored as the `centre` attribute. With the shading point's own Incoming
a lobe of exponent 10^3 would already dim by 20% across one point. It is an Emission shader of
strength 1, so a render with the Standard view transform reproduces the model's linear colour.
The parameters are read per point with Attribute nodes from packed vector attributes the importer
stores beside the PLY's columns (`lt_bg`, `lt_lobe{k}_dir`, `lt_lobe{k}_rgb`, the exponents and
flat tops three slots to a vector in `lt_exponents`, `lt_exponents1`, … and `lt_flat_tops`, …,
and `centre`): Eevee compiles at most 16 attributes into one material, and the single-float
columns of a two-lobe model would already need 17. Packed, a material holds 5 lobe slots with
flat tops and 6 without (`max_material_slots`).

Display: Eevee in Blender 3.4 does not draw point-cloud geometry, so the node group instances
a mesh on each point and realises it. The default is the surfel itself (native/README.md,
"Geometry"): a disc turned to the point's normal with the radius that covers the surfel's
rectangle, read from the packed `lt_disc` attribute (normal times radius), so neighbouring discs
overlap and the surface shows no holes, in Eevee and in Cycles. Icospheres (radius half the
voxel) and, for Cycles, real points (Mesh to Points) remain for models without surfels. The
node-group socket API moved in Blender 4.0 (`interface.new_socket` instead of `inputs.new`),
handled in `_new_socket`.
"""

from __future__ import annotations

import bpy

DISPLAY_DISCS = "DISCS"
DISPLAY_ICOSPHERES = "ICOSPHERES"
DISPLAY_POINTS = "POINTS"

PACKED_DISC = "lt_disc"  # the surfel's unit normal times its disc radius (metres)
# Sides of the polygon that stands for each disc. Its edges lie inside the circle, at cos(pi / n)
# of the radius, so the polygon's circumradius is the disc's radius over that.
DISC_SIDES = 8

PACKED_BACKGROUND = "lt_bg"
PACKED_EXPONENTS = "lt_exponents"  # x, y, z: the exponents of lobe slots 3g, 3g + 1, 3g + 2
PACKED_FLAT_TOPS = "lt_flat_tops"  # the same for the flat tops (radians)
# Eevee compiles at most this many attributes into one material.
EEVEE_MAX_ATTRIBUTES = 16


def packed_triple(base: str, group: int) -> str:
    """The packed exponents or flat tops of slots 3 * group to 3 * group + 2."""
    return base if group == 0 else f"{base}{group}"


def material_attributes(slots: int, flat_tops: bool) -> int:
    """Attributes the live material reads: lt_bg, centre, a direction and a colour per slot, and
    the packed exponents (and flat tops), three slots to a vector."""
    groups = -(-slots // 3)
    return 2 + 2 * slots + groups * (2 if flat_tops else 1)


def max_material_slots(flat_tops: bool) -> int:
    """The most lobe slots one material can evaluate within Eevee's attribute limit."""
    slots = 0
    while material_attributes(slots + 1, flat_tops) <= EEVEE_MAX_ATTRIBUTES:
        slots += 1
    return slots


def packed_lobe_dir(k: int) -> str:
    return f"lt_lobe{k}_dir"


def packed_lobe_rgb(k: int) -> str:
    return f"lt_lobe{k}_rgb"


def _attribute(nodes, name, x, y):
    node = nodes.new("ShaderNodeAttribute")
    node.attribute_type = "GEOMETRY"
    node.attribute_name = name
    node.location = (x, y)
    return node


def _math(nodes, links, operation, a, b=None, x=0, y=0, b_value=None):
    node = nodes.new("ShaderNodeMath")
    node.operation = operation
    node.location = (x, y)
    links.new(a, node.inputs[0])
    if b is not None:
        links.new(b, node.inputs[1])
    elif b_value is not None:
        node.inputs[1].default_value = b_value
    return node.outputs["Value"]


def _vector_math(nodes, operation: str, x: float, y: float):
    node = nodes.new("ShaderNodeVectorMath")
    node.operation = operation
    node.location = (x, y)
    return node


def _view_direction(nodes, links):
    """v = normalize(P + Incoming * View Distance - centre): from the point's centre (not the
    shaded spot on its disc) towards the camera, as the native renderer takes it per leaf."""
    geo = nodes.new("ShaderNodeNewGeometry")
    geo.location = (-1200, 600)
    camdata = nodes.new("ShaderNodeCameraData")
    camdata.location = (-1200, 300)
    to_cam = _vector_math(nodes, "SCALE", -1000, 500)  # Incoming * View Distance
    links.new(geo.outputs["Incoming"], to_cam.inputs[0])
    links.new(camdata.outputs["View Distance"], to_cam.inputs["Scale"])
    cam_pos = _vector_math(nodes, "ADD", -800, 500)
    links.new(geo.outputs["Position"], cam_pos.inputs[0])
    links.new(to_cam.outputs["Vector"], cam_pos.inputs[1])
    centre = _attribute(nodes, "centre", -1000, 250)
    rel = _vector_math(nodes, "SUBTRACT", -600, 500)
    links.new(cam_pos.outputs["Vector"], rel.inputs[0])
    links.new(centre.outputs["Vector"], rel.inputs[1])
    view = _vector_math(nodes, "NORMALIZE", -400, 500)
    links.new(rel.outputs["Vector"], view.inputs[0])
    return view.outputs["Vector"]


def _separated(nodes, links, attribute: str, y: float):
    """The three floats of a packed vector attribute (the lobes' exponents or flat tops)."""
    sep = nodes.new("ShaderNodeSeparateXYZ")
    sep.location = (-400, y)
    links.new(_attribute(nodes, attribute, -600, y).outputs["Vector"], sep.inputs[0])
    return sep


def _lobe_term(nodes, links, k: int, view, exponent, flat_top):
    """lobe_k.rgb * max(cos(max(theta_k - flat_k, 0)), 0) ^ lobe_k.exponent; without a flat top,
    max(dot(lobe_k.dir, v), 0) ^ lobe_k.exponent."""
    y = -500 - 700 * k
    direction = _attribute(nodes, packed_lobe_dir(k), -600, y)
    rgb = _attribute(nodes, packed_lobe_rgb(k), -600, y - 360)
    dot = _vector_math(nodes, "DOT_PRODUCT", 0, y)
    links.new(direction.outputs["Vector"], dot.inputs[0])
    links.new(view, dot.inputs[1])
    cosine = dot.outputs["Value"]
    if flat_top is not None:
        # cos(max(acos(c) - flat, 0)), with c clamped into acos's domain first.
        above = _math(nodes, links, "MAXIMUM", cosine, x=0, y=y - 120, b_value=-1.0)
        c = _math(nodes, links, "MINIMUM", above, x=0, y=y - 240, b_value=1.0)
        theta = _math(nodes, links, "ARCCOSINE", c, x=100, y=y - 240)
        off = _math(nodes, links, "SUBTRACT", theta, flat_top, x=200, y=y - 240)
        off = _math(nodes, links, "MAXIMUM", off, x=300, y=y - 240, b_value=0.0)
        cosine = _math(nodes, links, "COSINE", off, x=400, y=y - 240)
    clamp = _math(nodes, links, "MAXIMUM", cosine, x=200, y=y, b_value=0.0)
    power = _math(nodes, links, "POWER", clamp, exponent, x=400, y=y)
    scale = _vector_math(nodes, "SCALE", 600, y)
    links.new(rgb.outputs["Vector"], scale.inputs[0])
    links.new(power, scale.inputs["Scale"])
    return scale.outputs["Vector"], y


def build_live_material(name: str, lobe_slots: int, flat_tops: bool = False) -> bpy.types.Material:
    if lobe_slots > max_material_slots(flat_tops):
        raise ValueError(f"at most {max_material_slots(flat_tops)} lobe slots (got {lobe_slots})")
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes, links = mat.node_tree.nodes, mat.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    out.location = (1400, 0)
    emit = nodes.new("ShaderNodeEmission")
    emit.location = (1200, 0)
    emit.inputs["Strength"].default_value = 1.0
    links.new(emit.outputs["Emission"], out.inputs["Surface"])
    view = _view_direction(nodes, links)
    total = _attribute(nodes, PACKED_BACKGROUND, -600, 0).outputs["Vector"]
    groups = range(-(-lobe_slots // 3))
    exponents = [_separated(nodes, links, packed_triple(PACKED_EXPONENTS, g), -300 - 300 * g)
                 for g in groups]
    tops = [_separated(nodes, links, packed_triple(PACKED_FLAT_TOPS, g), -150 - 300 * g)
            for g in groups] if flat_tops else []
    for k in range(lobe_slots):
        g, c = divmod(k, 3)
        term, y = _lobe_term(nodes, links, k, view, exponents[g].outputs[c],
                             tops[g].outputs[c] if tops else None)
        add = _vector_math(nodes, "ADD", 800, y)
        links.new(total, add.inputs[0])
        links.new(term, add.inputs[1])
        total = add.outputs["Vector"]
    links.new(total, emit.inputs["Color"])
    return mat


def _new_socket(group, name, in_out, socket_type):
    if hasattr(group, "interface"):  # Blender 4.0 and later
        return group.interface.new_socket(name, in_out=in_out, socket_type=socket_type)
    sockets = group.inputs if in_out == "INPUT" else group.outputs
    return sockets.new(socket_type, name)


def _discs(nodes, links, points, size_scale: float):
    """An 8-sided disc per point, turned so that its +Z is the point's normal and scaled to its
    radius (both from `lt_disc`), realised so that the material reads the point attributes."""
    import math
    disc = nodes.new("GeometryNodeMeshCircle")
    disc.location = (0, -300)
    disc.fill_type = "NGON"
    disc.inputs["Vertices"].default_value = DISC_SIDES
    disc.inputs["Radius"].default_value = size_scale / math.cos(math.pi / DISC_SIDES)
    attr = nodes.new("GeometryNodeInputNamedAttribute")
    attr.location = (-200, -150)
    attr.data_type = "FLOAT_VECTOR"
    attr.inputs["Name"].default_value = PACKED_DISC
    # Blender 3.x has one output per data type, all named "Attribute"; the vector one is enabled.
    vector = next(o for o in attr.outputs if o.enabled and o.type == "VECTOR")
    # Align Rotation to Vector replaced Align Euler to Vector in Blender 4.2.
    kind = "FunctionNodeAlignRotationToVector" if bpy.app.version >= (4, 2, 0) \
        else "FunctionNodeAlignEulerToVector"
    align = nodes.new(kind)
    align.location = (0, -150)
    align.axis = "Z"
    links.new(vector, align.inputs["Vector"])
    length = nodes.new("ShaderNodeVectorMath")
    length.location = (0, 0)
    length.operation = "LENGTH"
    links.new(vector, length.inputs[0])
    inst = nodes.new("GeometryNodeInstanceOnPoints")
    inst.location = (200, 0)
    links.new(points, inst.inputs["Points"])
    links.new(disc.outputs["Mesh"], inst.inputs["Instance"])
    links.new(align.outputs["Rotation"], inst.inputs["Rotation"])
    links.new(length.outputs["Value"], inst.inputs["Scale"])
    real = nodes.new("GeometryNodeRealizeInstances")
    real.location = (400, 0)
    links.new(inst.outputs["Instances"], real.inputs["Geometry"])
    return real.outputs["Geometry"]


def build_display_group(name: str, material: bpy.types.Material, radius_m: float,
                        display: str, size_scale: float = 1.0) -> bpy.types.NodeTree:
    group = bpy.data.node_groups.new(name, "GeometryNodeTree")
    _new_socket(group, "Geometry", "INPUT", "NodeSocketGeometry")
    _new_socket(group, "Geometry", "OUTPUT", "NodeSocketGeometry")
    nodes, links = group.nodes, group.links
    gin = nodes.new("NodeGroupInput")
    gout = nodes.new("NodeGroupOutput")
    gout.location = (800, 0)
    if display == DISPLAY_POINTS:
        to_points = nodes.new("GeometryNodeMeshToPoints")
        to_points.location = (200, 0)
        to_points.inputs["Radius"].default_value = radius_m
        links.new(gin.outputs[0], to_points.inputs["Mesh"])
        shaped = to_points.outputs["Points"]
    elif display == DISPLAY_DISCS:
        shaped = _discs(nodes, links, gin.outputs[0], size_scale)
    elif display == DISPLAY_ICOSPHERES:
        ico = nodes.new("GeometryNodeMeshIcoSphere")
        ico.location = (0, -200)
        ico.inputs["Radius"].default_value = radius_m
        ico.inputs["Subdivisions"].default_value = 1
        inst = nodes.new("GeometryNodeInstanceOnPoints")
        inst.location = (200, 0)
        links.new(gin.outputs[0], inst.inputs["Points"])
        links.new(ico.outputs["Mesh"], inst.inputs["Instance"])
        # Realised, the point attributes land on the icosphere vertices, where Attribute nodes
        # read them in Eevee as well as in Cycles.
        real = nodes.new("GeometryNodeRealizeInstances")
        real.location = (400, 0)
        links.new(inst.outputs["Instances"], real.inputs["Geometry"])
        shaped = real.outputs["Geometry"]
    else:
        raise ValueError(f"unknown display {display!r}")
    setmat = nodes.new("GeometryNodeSetMaterial")
    setmat.location = (600, 0)
    setmat.inputs["Material"].default_value = material
    links.new(shaped, setmat.inputs["Geometry"])
    links.new(setmat.outputs["Geometry"], gout.inputs[0])
    return group
