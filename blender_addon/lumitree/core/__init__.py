"""bpy-free core of the lumitree add-on: ring geometry, intrinsics, effects and metadata.

Nothing in this package imports bpy, so it is tested with plain pytest."""
