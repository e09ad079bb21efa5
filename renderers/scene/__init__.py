"""The scene model: immutable scene data, checked against the standing assumptions.

Takes spheres, lights, a camera and shading (or a scene file); gives a checked, normalized
:class:`~renderers.scene.model.Scene` (``model``), the exact checks of chapter §2 (``assumptions``), the pinhole
camera and pixel grid (``camera``) and the large layouts used for scale (``layouts``).
"""
