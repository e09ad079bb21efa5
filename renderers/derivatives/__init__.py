"""Cell 6: derivatives of the image with visibility, and the quadrature they rest on.

Takes a scene, a parameter and a size; gives a :class:`~renderers.derivatives.image.Derivative`, the smooth
part and the boundary's Dirac part (``image``), integrated by the adaptive pixel averages of
``quadrature``.
"""
