"""Small builders shared by the example scene scripts (bpy; Blender 3.4 and 4.x).

A scene script builds its objects into the current scene and declares EFFECTS, the light paths
the capture must simulate (see blender_addon/lumitree/core/effects.py)."""

import math

import bpy
import mathutils


def principled(name, base_color, roughness, specular=0.5):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    node = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    node.inputs["Base Color"].default_value = (*base_color, 1.0)
    node.inputs["Roughness"].default_value = roughness
    # Blender 4.0 renamed "Specular" to "Specular IOR Level" (same 0.5 = 4% reflectance default).
    key = "Specular" if "Specular" in node.inputs else "Specular IOR Level"
    node.inputs[key].default_value = specular
    return mat


def matte(name, base_color):
    """A Lambertian material (Diffuse BSDF, roughness 0). Principled BSDF is not matte even with
    specular 0: its Disney diffuse term brightens towards grazing angles (retro-reflection), which
    is view dependence a scene called 'diffuse' must not have."""
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    nodes = mat.node_tree.nodes
    for node in list(nodes):
        if node.type == "BSDF_PRINCIPLED":
            nodes.remove(node)
    diffuse = nodes.new("ShaderNodeBsdfDiffuse")
    diffuse.inputs["Color"].default_value = (*base_color, 1.0)
    diffuse.inputs["Roughness"].default_value = 0.0
    output = next(n for n in nodes if n.type == "OUTPUT_MATERIAL")
    mat.node_tree.links.new(diffuse.outputs["BSDF"], output.inputs["Surface"])
    return mat


def sphere(name, location, radius, material):
    bpy.ops.mesh.primitive_uv_sphere_add(segments=64, ring_count=32, radius=radius,
                                         location=location)
    obj = bpy.context.active_object
    obj.name = name
    bpy.ops.object.shade_smooth()
    obj.data.materials.append(material)
    return obj


def floor(size=8.0, z=0.0):
    bpy.ops.mesh.primitive_plane_add(size=size, location=(0.0, 0.0, z))
    obj = bpy.context.active_object
    obj.name = "floor"
    obj.data.materials.append(matte("floor_matte", (0.5, 0.5, 0.5)))
    return obj


def point_light(name, location, energy_w, radius_m=0.1, color=(1.0, 1.0, 1.0)):
    data = bpy.data.lights.new(name, type="POINT")
    data.energy = energy_w
    data.shadow_soft_size = radius_m
    data.color = color
    obj = bpy.data.objects.new(name, data)
    obj.location = location
    bpy.context.scene.collection.objects.link(obj)
    return obj


def spot_light(name, location, target, energy_w, spot_size_deg, spot_blend=0.15,
               radius_m=0.05, color=(1.0, 1.0, 1.0)):
    """A spot light at `location` aimed at `target` (it shines along its local -Z): a point light
    whose cone of `spot_size_deg` (the whole angle, as Blender's Size) softens over the inner
    `spot_blend` share of its edge."""
    data = bpy.data.lights.new(name, type="SPOT")
    data.energy = energy_w
    data.spot_size = math.radians(spot_size_deg)
    data.spot_blend = spot_blend
    data.shadow_soft_size = radius_m
    data.color = color
    return _aimed(name, data, location, target)


def _aimed(name, data, location, target):
    """A light object at `location` whose local -Z, the way Blender's spot and area lights shine,
    points at `target`."""
    obj = bpy.data.objects.new(name, data)
    obj.location = location
    aim = mathutils.Vector(target) - mathutils.Vector(location)
    obj.rotation_euler = aim.to_track_quat("-Z", "Y").to_euler()
    bpy.context.scene.collection.objects.link(obj)
    return obj


def black_world():
    """No environment light: every highlight comes from a declared light."""
    world = bpy.data.worlds.new("lumitree_black") if bpy.context.scene.world is None \
        else bpy.context.scene.world
    bpy.context.scene.world = world
    world.use_nodes = True
    bg = world.node_tree.nodes.get("Background")
    if bg is not None:
        bg.inputs["Color"].default_value = (0.0, 0.0, 0.0, 1.0)
        bg.inputs["Strength"].default_value = 0.0


def roughness_for_exponent(n):
    """Principled roughness whose GGX lobe has the half-maximum width of a Phong cos^n lobe:
    n ~ 0.84 / alpha^2 with alpha = roughness^2 (native/README.md, "Numerics")."""
    return math.sqrt(math.sqrt(0.84 / n))


def _checker(mat, color_a, color_b, scale):
    """A Checker Texture node on the object's generated coordinates, returned for linking."""
    nodes = mat.node_tree.nodes
    checker = nodes.new("ShaderNodeTexChecker")
    checker.inputs["Color1"].default_value = (*color_a, 1.0)
    checker.inputs["Color2"].default_value = (*color_b, 1.0)
    checker.inputs["Scale"].default_value = scale
    return checker


def checker_matte(name, color_a, color_b, scale):
    """A Lambertian material whose colour is a checker of two colours."""
    mat = matte(name, color_a)
    diffuse = next(n for n in mat.node_tree.nodes if n.type == "BSDF_DIFFUSE")
    checker = _checker(mat, color_a, color_b, scale)
    mat.node_tree.links.new(checker.outputs["Color"], diffuse.inputs["Color"])
    return mat


def checker_principled(name, color_a, color_b, roughness, scale, specular=0.5):
    """A Principled BSDF whose base colour is a checker of two colours."""
    mat = principled(name, color_a, roughness, specular)
    node = next(n for n in mat.node_tree.nodes if n.type == "BSDF_PRINCIPLED")
    checker = _checker(mat, color_a, color_b, scale)
    mat.node_tree.links.new(checker.outputs["Color"], node.inputs["Base Color"])
    return mat


def sun(name, elevation_deg, azimuth_deg, strength, angle_deg=0.53, color=(1.0, 1.0, 1.0)):
    """A sun light shining from (elevation, azimuth), with the given angular diameter."""
    data = bpy.data.lights.new(name, type="SUN")
    data.energy = strength
    data.angle = math.radians(angle_deg)
    data.color = color
    obj = bpy.data.objects.new(name, data)
    # A sun shines down its local -Z: turn +Z towards the sun.
    obj.rotation_euler = (math.radians(90.0 - elevation_deg), 0.0, math.radians(azimuth_deg + 90.0))
    obj.location = (0.0, 0.0, 10.0)
    bpy.context.scene.collection.objects.link(obj)
    return obj


def sky_world(color, strength=1.0):
    """A uniform sky: environment light from every direction, reflected by glossy surfaces."""
    world = bpy.data.worlds.new("lumitree_sky") if bpy.context.scene.world is None \
        else bpy.context.scene.world
    bpy.context.scene.world = world
    world.use_nodes = True
    bg = world.node_tree.nodes.get("Background")
    bg.inputs["Color"].default_value = (*color, 1.0)
    bg.inputs["Strength"].default_value = strength


def area_light(name, location, target, energy_w, size_m, shape="RECTANGLE",
               color=(1.0, 1.0, 1.0)):
    """An area light at `location` facing `target` (it emits along its local -Z, with the
    cosine falloff of a flat emitter). `size_m` is (x, y), or one number for a square or disc."""
    data = bpy.data.lights.new(name, type="AREA")
    data.energy = energy_w
    data.shape = shape
    sx, sy = (size_m, size_m) if isinstance(size_m, (int, float)) else size_m
    data.size = sx
    if shape in {"RECTANGLE", "ELLIPSE"}:
        data.size_y = sy
    data.color = color
    return _aimed(name, data, location, target)
