"""The Compare panel (3D View > Sidebar > lumitree) and its settings."""

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, StringProperty

from . import nodes, preferences
from .core import methods
from .core.pipeline import PipelineError, resolve_executable

# Blender keeps only pointers into the list an items callback returns: it must outlive the call.
_method_items_alive = []


def _registry(context):
    """The executable's method list (core/methods.py), or None and the reason."""
    try:
        exe = resolve_executable(preferences.executable(context or bpy.context))
        return methods.query(exe), ""
    except (methods.MethodsError, PipelineError) as e:
        return None, str(e)


def _method_items(self, context):
    listing, error = _registry(context)
    if listing is None:
        items = [("UNAVAILABLE", "(no lumitree)", error, 0)]
    else:
        items = [(m.name, m.name, m.summary, i) for i, m in enumerate(listing.methods)]
    _method_items_alive[:] = items
    return _method_items_alive


# The choice is kept by name (method_name), so it survives another build listing the methods in
# another order; empty means the registry's default.
def _get_method(self):
    listing, _ = _registry(bpy.context)
    if listing is None:
        return 0
    names = listing.names()
    name = self.method_name if self.method_name in names else listing.default
    return names.index(name)


def _set_method(self, value):
    listing, _ = _registry(bpy.context)
    if listing is not None and 0 <= value < len(listing.methods):
        self.method_name = listing.methods[value].name


class LUMITREE_PG_compare(bpy.types.PropertyGroup):
    dataset: StringProperty(name="Dataset", subtype="DIR_PATH", default="//lumitree_dataset",
                            description="Folder holding transforms.json")
    output_dir: StringProperty(name="Output", subtype="DIR_PATH", default="//lumitree_result",
                               description="Folder for model.lumitree, model.ply, render/ and "
                                           "metrics.json")
    method_name: StringProperty(name="Method Name", default="",
                                description="The chosen method's name; empty: lumitree's default")
    method: EnumProperty(name="Method", items=_method_items, get=_get_method, set=_set_method,
                         description="Reconstruction method, as `lumitree methods` lists them")
    display: EnumProperty(name="Display", items=[
        (nodes.DISPLAY_DISCS, "Discs", "Surfels as discs: Eevee and Cycles"),
        (nodes.DISPLAY_ICOSPHERES, "Icospheres", "Eevee and Cycles"),
        (nodes.DISPLAY_POINTS, "Points", "Cycles only")], default=nodes.DISPLAY_DISCS)
    test_view: IntProperty(name="Test View", default=0, min=0)
    # The last comparison's metrics, shown in the panel (negative: not known).
    shown_view: StringProperty(name="View", default="")
    psnr_db: FloatProperty(name="PSNR", default=-1.0, precision=2, unit="NONE")
    ssim: FloatProperty(name="SSIM", default=-1.0, precision=3)
    highlight_psnr_db: FloatProperty(name="Highlight PSNR", default=-1.0, precision=2)
    yee_fail_fraction: FloatProperty(name="Yee Fail", default=-1.0, precision=4)


class LUMITREE_PT_compare(bpy.types.Panel):
    bl_label = "Compare"
    bl_idname = "LUMITREE_PT_compare"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "lumitree"

    def draw(self, context):
        p = context.scene.lumitree_compare
        col = self.layout.column()
        col.prop(p, "dataset")
        col.prop(p, "output_dir")
        col.prop(p, "method")
        col.prop(p, "display")
        col.operator("lumitree.reconstruct", icon="PLAY")
        col.separator()
        col.operator("lumitree.import_model", icon="IMPORT")
        row = col.row(align=True)
        row.operator("lumitree.import_cameras", icon="CAMERA_DATA")
        row.operator("lumitree.import_samples", icon="POINTCLOUD_DATA")
        col.separator()
        col.prop(p, "test_view")
        col.operator("lumitree.show_comparison", icon="IMAGE")
        if p.shown_view:
            box = col.box()
            box.label(text=f"View {p.shown_view}")
            box.label(text=f"PSNR {p.psnr_db:.2f} dB")
            for label, value, fmt in (("SSIM", p.ssim, "{:.3f}"),
                                      ("Highlight PSNR", p.highlight_psnr_db, "{:.2f} dB"),
                                      ("Yee fail", p.yee_fail_fraction, "{:.4f}")):
                box.label(text=f"{label} " + (fmt.format(value) if value >= 0 else "n/a"))
            box.label(text="Images: lumitree truth / render / error")


classes = (LUMITREE_PG_compare, LUMITREE_PT_compare)


def register():
    bpy.types.Scene.lumitree_compare = bpy.props.PointerProperty(type=LUMITREE_PG_compare)


def unregister():
    del bpy.types.Scene.lumitree_compare
