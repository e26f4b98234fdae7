import bpy

import lumitree


def _import_menu_funcs():
    return [f.__name__ for f in bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()]


def test_register_and_unregister_leave_nothing_behind():
    classes = lumitree.all_classes()
    names = [cls.__name__ for cls in classes]
    assert len(names) >= 10
    menus_before = _import_menu_funcs()
    lumitree.register()
    try:
        assert hasattr(bpy.types.Scene, "lumitree_capture")
        assert hasattr(bpy.types.Scene, "lumitree_compare")
        assert bpy.ops.lumitree.render_ring.idname() == "LUMITREE_OT_render_ring"
        assert bpy.ops.lumitree.import_model.idname() == "LUMITREE_OT_import_model"
        assert all(cls.is_registered for cls in classes)
        assert "menu_import" in _import_menu_funcs()
    finally:
        lumitree.unregister()
    assert not hasattr(bpy.types.Scene, "lumitree_capture")
    assert not hasattr(bpy.types.Scene, "lumitree_compare")
    assert not any(cls.is_registered for cls in classes)
    assert not any(hasattr(bpy.types, n) for n in names)
    assert _import_menu_funcs() == menus_before
    lumitree.register()  # and again: registration is repeatable
    lumitree.unregister()
    assert _import_menu_funcs() == menus_before
