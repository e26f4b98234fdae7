"""Properties, the Render Ring operator and the sidebar panel (thin bpy layer)."""


import bpy
from bpy.props import (BoolProperty, FloatProperty, FloatVectorProperty, IntProperty,
                       PointerProperty, StringProperty)

from . import modal_progress


class LUMITREE_PG_capture(bpy.types.PropertyGroup):
    output_dir: StringProperty(name="Dataset", subtype="DIR_PATH", default="//lumitree_dataset",
                               description="Folder the dataset is written to")
    rings: IntProperty(name="Rings", default=8, min=1, max=64)
    per_ring: IntProperty(name="Per Ring", default=8, min=1, max=256)
    elevation_min: FloatProperty(name="Elevation Min", default=10.0, min=-90.0, max=90.0,
                                 description="Lowest ring, degrees above the target")
    elevation_max: FloatProperty(name="Elevation Max", default=70.0, min=-90.0, max=90.0)
    stagger: FloatProperty(name="Stagger", default=22.5, min=0.0, max=360.0,
                           description="Azimuth offset added per ring, degrees")
    test_views: IntProperty(name="Test Views", default=8, min=0, max=256)
    resolution: IntProperty(name="Resolution", default=256, min=1, max=8192, subtype="PIXEL")
    samples: IntProperty(name="Samples", default=64, min=1, max=65536)
    auto_frame: BoolProperty(name="Frame Automatically", default=True,
                             description="Radius and target from the bounds of the objects")
    radius: FloatProperty(name="Radius", default=6.0, min=1e-3, unit="LENGTH")
    target: FloatVectorProperty(name="Target", size=3, unit="LENGTH")
    effects: StringProperty(name="Effects", default="",
                            description="Comma-separated effects to simulate; empty: the scene's")
    overwrite: BoolProperty(name="Overwrite", default=False)


class LUMITREE_OT_render_ring(bpy.types.Operator):
    """Render the camera rings and held-out views into a lumitree dataset"""
    bl_idname = "lumitree.render_ring"
    bl_label = "Render Ring"
    bl_options = {"REGISTER"}

    _timer = None
    _steps = None

    def invoke(self, context, event):
        from .capture import CaptureError
        try:
            self._steps = self._start(context)
        except (CaptureError, ValueError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self._timer = modal_progress.begin(context, self, 0.05)
        return {"RUNNING_MODAL"}

    def execute(self, context):  # headless or scripted call: run to completion
        from .capture import CaptureError
        try:
            for done, total, message in self._start(context):
                print(f"[{done}/{total}] {message}")
        except (CaptureError, ValueError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, "lumitree dataset written")
        return {"FINISHED"}

    def _start(self, context):
        from .capture import CaptureSettings, capture_steps
        from .core.rings import RingSettings
        p = context.scene.lumitree_capture
        settings = CaptureSettings(
            ring=RingSettings(p.rings, p.per_ring, p.elevation_min, p.elevation_max, p.stagger,
                              p.test_views),
            resolution=p.resolution, samples=p.samples,
            radius_m=None if p.auto_frame else p.radius,
            target=None if p.auto_frame else tuple(p.target),
            effects=[e for e in p.effects.split(",")] if p.effects.strip() else None,
            overwrite=p.overwrite)
        return capture_steps(context.scene, bpy.path.abspath(p.output_dir), settings)

    def modal(self, context, event):
        from .capture import CaptureError
        if event.type == "ESC":
            self._finish(context)
            self._steps.close()  # runs the generator's cleanup: no partial dataset is left
            self.report({"WARNING"}, "capture cancelled")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        try:
            done, total, message = next(self._steps)
        except StopIteration:
            self._finish(context)
            self.report({"INFO"}, "lumitree dataset written")
            return {"FINISHED"}
        except (CaptureError, ValueError) as e:
            self._finish(context)
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        modal_progress.update(context, done / max(total, 1), f"{done}/{total} {message}")
        return {"RUNNING_MODAL"}

    def _finish(self, context):
        modal_progress.end(context, self._timer)
        self._timer = None


class LUMITREE_PT_capture(bpy.types.Panel):
    bl_label = "Capture"
    bl_idname = "LUMITREE_PT_capture"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "lumitree"

    def draw(self, context):
        p = context.scene.lumitree_capture
        col = self.layout.column()
        col.prop(p, "output_dir")
        row = col.row(align=True)
        row.prop(p, "rings")
        row.prop(p, "per_ring")
        row = col.row(align=True)
        row.prop(p, "elevation_min")
        row.prop(p, "elevation_max")
        col.prop(p, "stagger")
        col.prop(p, "test_views")
        col.prop(p, "resolution")
        col.prop(p, "samples")
        col.prop(p, "auto_frame")
        sub = col.column()
        sub.enabled = not p.auto_frame
        sub.prop(p, "radius")
        sub.prop(p, "target")
        col.prop(p, "effects")
        col.prop(p, "overwrite")
        col.operator(LUMITREE_OT_render_ring.bl_idname, icon="RENDER_STILL")


classes = (LUMITREE_PG_capture, LUMITREE_OT_render_ring, LUMITREE_PT_capture)


def register():  # after the classes are registered (see __init__.py)
    bpy.types.Scene.lumitree_capture = PointerProperty(type=LUMITREE_PG_capture)


def unregister():  # before the classes are unregistered
    del bpy.types.Scene.lumitree_capture
