"""The symbolic chamber renderer and its fused numba backend.

Takes a normalized scene, its plan and a size; gives a :class:`~renderers.frame.Frame`: the chambers
assembled per tile (``renderer``), over the tiles' culled surfaces and blockers (``tiles``), on the
reference numpy backend or the fused kernel (``fused``).
"""
