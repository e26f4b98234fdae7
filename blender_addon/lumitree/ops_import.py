"""Operators that import lumitree results: the model's points, the dataset's cameras and a
subsample of its raw samples. File > Import and the sidebar panel call them."""

import time

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import importer, nodes

_DISPLAYS = [
    (nodes.DISPLAY_DISCS, "Discs", "Each point's surfel as a disc along its normal: Eevee and "
                                   "Cycles, no holes"),
    (nodes.DISPLAY_ICOSPHERES, "Icospheres", "Small icospheres per point: Eevee and Cycles"),
    (nodes.DISPLAY_POINTS, "Points", "Real points (Mesh to Points): Cycles only, lighter"),
]


class LUMITREE_OT_import_model(bpy.types.Operator, ImportHelper):
    """Import a model exported by `lumitree export` as points with live highlights"""
    bl_idname = "lumitree.import_model"
    bl_label = "Import lumitree Model (.ply)"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".ply"
    filter_glob: StringProperty(default="*.ply", options={"HIDDEN"})
    display: EnumProperty(name="Display", items=_DISPLAYS, default=nodes.DISPLAY_DISCS)
    size_scale: FloatProperty(name="Point Size", default=1.0, min=0.01, max=10.0,
                              description="Disc radius relative to the surfel's, or icosphere "
                                          "and point diameter relative to the voxel")

    def execute(self, context):
        start = time.perf_counter()
        try:
            obj = importer.import_model(context, self.filepath, display=self.display,
                                        size_scale=self.size_scale)
        except importer.ImportFailure as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        seconds = time.perf_counter() - start
        obj["lumitree_import_seconds"] = seconds
        self.report({"INFO"}, f"lumitree: imported {len(obj.data.vertices)} points "
                              f"({obj['lumitree_method']}) in {seconds:.2f} s")
        importer.report_lobes_not_shown(self, obj)
        return {"FINISHED"}


class LUMITREE_OT_import_cameras(bpy.types.Operator):
    """Import the dataset's cameras, one per train and test view"""
    bl_idname = "lumitree.import_cameras"
    bl_label = "Import Dataset Cameras"
    bl_options = {"REGISTER", "UNDO"}

    dataset: StringProperty(name="Dataset", subtype="DIR_PATH")
    set_resolution: BoolProperty(name="Set Resolution", default=True,
                                 description="Set the scene's resolution to the dataset's")

    def execute(self, context):
        path = bpy.path.abspath(self.dataset or context.scene.lumitree_compare.dataset)
        try:
            cams = importer.import_cameras(context, path, set_resolution=self.set_resolution)
        except importer.ImportFailure as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"lumitree: imported {len(cams)} cameras")
        return {"FINISHED"}


class LUMITREE_OT_import_samples(bpy.types.Operator):
    """Import a subsample of the dataset's raw samples (unprojected pixels) as coloured points"""
    bl_idname = "lumitree.import_samples"
    bl_label = "Import Raw Samples"
    bl_options = {"REGISTER", "UNDO"}

    dataset: StringProperty(name="Dataset", subtype="DIR_PATH")
    stride: IntProperty(name="Pixel Stride", default=4, min=1, max=64,
                        description="Keep every n-th pixel in x and in y")
    max_views: IntProperty(name="Views", default=8, min=1, max=4096,
                           description="Use at most this many train views, evenly spread")

    def execute(self, context):
        path = bpy.path.abspath(self.dataset or context.scene.lumitree_compare.dataset)
        try:
            obj = importer.import_samples(context, path, stride=self.stride,
                                          max_views=self.max_views)
        except importer.ImportFailure as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"lumitree: imported {len(obj.data.vertices)} raw samples")
        return {"FINISHED"}


def menu_import(self, context):
    self.layout.operator(LUMITREE_OT_import_model.bl_idname, text="lumitree Model (.ply)")


classes = (LUMITREE_OT_import_model, LUMITREE_OT_import_cameras, LUMITREE_OT_import_samples)


def register():
    bpy.types.TOPBAR_MT_file_import.append(menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
