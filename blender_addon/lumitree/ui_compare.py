"""The Compare panel (3D View > Sidebar > lumitree) and its settings."""

import bpy
from bpy.props import EnumProperty, FloatProperty, IntProperty, StringProperty

from . import nodes

METHODS = [(m, m, "") for m in ("auto", "phong", "intuitive", "diffuse", "sh2", "sh3", "raw")]


class LUMITREE_PG_compare(bpy.types.PropertyGroup):
    dataset: StringProperty(name="Dataset", subtype="DIR_PATH", default="//lumitree_dataset",
                            description="Folder holding transforms.json")
    output_dir: StringProperty(name="Output", subtype="DIR_PATH", default="//lumitree_result",
                               description="Folder for model.lumitree, model.ply, render/ and "
                                           "metrics.json")
    method: EnumProperty(name="Method", items=METHODS, default="auto")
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
