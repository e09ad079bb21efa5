"""Which effects a scene calls for, and the plan that simulates only those.

Takes a scene; gives its :class:`~renderers.effects.plan.Plan` (data, never code), decided once by
:func:`~renderers.effects.analysis.analyse` on the conservative geometry of ``bounds``, with the a priori
rounding radii of ``rounding`` that every cull margin and every comparison tolerance is built from.
"""
