import bpy

import lumitree
from lumitree import ui


def test_register_and_unregister_leave_nothing_behind():
    names = ("LUMITREE_OT_render_ring", "LUMITREE_PT_capture", "LUMITREE_PG_capture")
    lumitree.register()
    try:
        assert hasattr(bpy.types.Scene, "lumitree_capture")
        assert bpy.ops.lumitree.render_ring.idname() == "LUMITREE_OT_render_ring"
        assert all(cls.is_registered for cls in ui.classes)
    finally:
        lumitree.unregister()
    assert not hasattr(bpy.types.Scene, "lumitree_capture")
    assert not any(cls.is_registered for cls in ui.classes)
    assert not any(hasattr(bpy.types, n) for n in names)
    lumitree.register()  # and again: registration is repeatable
    lumitree.unregister()
