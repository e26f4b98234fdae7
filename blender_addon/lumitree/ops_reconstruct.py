"""The Reconstruct operator: runs the lumitree executable (reconstruct, export, render of the
test views, compare) in a subprocess while Blender stays responsive, then imports the result."""

import os

import bpy
from bpy.props import StringProperty

from . import importer, modal_progress, preferences
from .core import methods
from .core.pipeline import Outputs, Pipeline, PipelineError, resolve_executable, steps


def _default_method(exe: str) -> str:
    """The executable's own default method, when the panel has none chosen."""
    try:
        return methods.query(exe).default
    except methods.MethodsError as e:
        raise PipelineError(str(e)) from None


class LUMITREE_OT_reconstruct(bpy.types.Operator):
    """Reconstruct the dataset with lumitree and import the model, cameras and metrics"""
    bl_idname = "lumitree.reconstruct"
    bl_label = "Reconstruct"
    bl_options = {"REGISTER"}

    executable: StringProperty(name="Executable", default="", options={"SKIP_SAVE"},
                               description="lumitree executable; empty: the add-on preferences'")

    _timer = None
    _pipeline = None
    _outputs = None
    _method = ""

    def _prepare(self, context):
        p = context.scene.lumitree_compare
        exe = resolve_executable(self.executable or preferences.executable(context))
        dataset = bpy.path.abspath(p.dataset)
        if not os.path.isfile(os.path.join(dataset, "transforms.json")):
            raise PipelineError(f"{dataset}: no transforms.json (set the panel's Dataset)")
        self._outputs = Outputs(bpy.path.abspath(p.output_dir))
        try:
            os.makedirs(self._outputs.folder, exist_ok=True)
        except OSError as e:
            raise PipelineError(f"{self._outputs.folder}: cannot create: {e.strerror}") from None
        self._method = p.method_name or _default_method(exe)
        self._pipeline = Pipeline(steps(exe, dataset, self._outputs, self._method))

    def execute(self, context):  # headless or scripted: blocking
        try:
            self._prepare(context)
            self._pipeline.run_to_end()
        except PipelineError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        return self._import(context)

    def invoke(self, context, event):
        try:
            self._prepare(context)
        except PipelineError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self._timer = modal_progress.begin(context, self, 0.1)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type == "ESC":
            self._pipeline.cancel()
            self._finish(context)
            self.report({"WARNING"}, "lumitree: reconstruction cancelled")
            return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        if self._pipeline.poll():
            modal_progress.update(context, self._pipeline.fraction, self._pipeline.message)
            return {"RUNNING_MODAL"}
        self._finish(context)
        if self._pipeline.error:
            self.report({"ERROR"}, self._pipeline.error)
            return {"CANCELLED"}
        return self._import(context)

    def _finish(self, context):
        modal_progress.end(context, self._timer)
        self._timer = None

    def _import(self, context):
        p = context.scene.lumitree_compare
        try:
            obj = importer.import_model(context, self._outputs.ply, display=p.display,
                                        name=f"lumitree {self._method}")
            if not any(o.get("lumitree_frame") is not None for o in bpy.data.objects):
                importer.import_cameras(context, bpy.path.abspath(p.dataset))
        except importer.ImportFailure as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"lumitree: reconstructed {len(obj.data.vertices)} points "
                              f"({self._method}); results in {self._outputs.folder}")
        importer.report_lobes_not_shown(self, obj)
        return {"FINISHED"}


classes = (LUMITREE_OT_reconstruct,)
