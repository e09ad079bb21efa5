"""The predicates a pixel is decided by, in every formulation, and the exact oracle.

Takes points, segments and spheres as arrays; gives the shadow test (``shadow``: roots, the
Schur-complement product, certified), the camera ray's hit and ordering signs (``visibility``), and the
exact oracle renderer that decides every chamber with certainty (``exact``).
"""
