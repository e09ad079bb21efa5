"""The numeric baseline: per-pixel branching and explicit camera roots.

Takes a normalized scene and a size; gives a :class:`~renderers.frame.Frame` (``baseline``: the per-pixel
loop and its vectorized form).
"""
