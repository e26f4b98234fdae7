"""The Show Comparison operator: truth, render and error images of one test view."""

import os

import bpy
from bpy.props import IntProperty

from . import comparison
from .importer import ImportFailure


class LUMITREE_OT_show_comparison(bpy.types.Operator):
    """Load a test view's ground truth, lumitree render and error heat map into the Image Editor"""
    bl_idname = "lumitree.show_comparison"
    bl_label = "Show Comparison"
    bl_options = {"REGISTER"}

    test_view: IntProperty(name="Test View", default=-1, min=-1,
                           description="Index among the test views; -1: the panel's")

    def execute(self, context):
        p = context.scene.lumitree_compare
        out = bpy.path.abspath(p.output_dir)
        index = self.test_view if self.test_view >= 0 else p.test_view
        try:
            r = comparison.show(bpy.path.abspath(p.dataset), os.path.join(out, "render"), index,
                                os.path.join(out, "metrics.json"))
        except ImportFailure as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        p.shown_view = r.label
        p.psnr_db = r.psnr_db
        p.ssim = r.ssim if r.ssim is not None else -1.0
        p.highlight_psnr_db = r.highlight_psnr_db if r.highlight_psnr_db is not None else -1.0
        p.yee_fail_fraction = r.yee_fail_fraction if r.yee_fail_fraction is not None else -1.0
        for area in context.screen.areas if context.screen else ():
            if area.type == "IMAGE_EDITOR":
                area.spaces.active.image = bpy.data.images[comparison.IMAGE_ERROR]
        self.report({"INFO"}, f"lumitree: {r.label}: PSNR {r.psnr_db:.2f} dB")
        return {"FINISHED"}


classes = (LUMITREE_OT_show_comparison,)
