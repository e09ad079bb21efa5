"""Every compiled kernel of the runtime, loaded from the disk cache or compiled into it, one step at a time.

numba compiles a kernel on its first call.  A first frame on a new machine
would otherwise pay for it unannounced (seconds per kernel); ``symrender warm``
and the first render of a process walk :data:`STEPS` with a progress bar
instead.  Each step calls its kernels once on a few inputs with the argument
types of the real calls, so that what it compiles is what a render loads.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator

import numpy as np

from .derivatives import image as derivatives
from .derivatives import quadrature
from .predicates import shadow
from .scene.model import Scene
from .symbolic import fused
from .symbolic import renderer as symbolic


def _tile_kernel() -> None:
    symbolic.render_symbolic(Scene.default().normalized(), 2, 2, backend="fused")


def _point_kernel() -> None:
    symbolic.shade_points(Scene.default().normalized(), np.array([0.0]), np.array([0.0]))


def _predicates() -> None:
    # a segment through a sphere, and one tangent to it (Delta = 0: the filter cannot decide, the refinement runs)
    p = np.zeros((2, 3))
    light = np.array([[0.0, 0.0, 4.0], [0.0, 0.0, 4.0]])
    c = np.array([[0.0, 0.0, 2.0], [0.5, 0.0, 2.0]])
    r = np.array([0.5, 0.5])
    for method in shadow.METHODS:
        shadow.blocked(p, light, c, r, method=method)
    shadow.delta_sign(p, light, c, r)
    shadow.stable_terms(p, light, c, r)
    shadow.stage1_terms(p, light, c, r)


def _gradients() -> None:
    x = np.array([0.0])
    for fn in derivatives._GRADIENT_MODELS:
        derivatives._compiled(fn, x, x, 2.0, 0.0, 0.0, 5.0, 1.0, 2.0, 2.0, 0.0)


def _halvings() -> None:
    # a bracket [0, 1] halved twice onto the step at 0.3
    zero = np.zeros(1)
    quadrature._descend(lambda x, y: (x > 0.3).astype(np.int64), zero, np.ones(1), zero, np.zeros(1, np.int64), 2)


#: (what the step loads or compiles, the call that does it)
STEPS: tuple[tuple[str, Callable[[], None]], ...] = (
    ("the fused tile kernel", _tile_kernel),
    ("the fused point kernel", _point_kernel),
    ("the filtered shadow predicates", _predicates),
    ("the light gradients", _gradients),
    ("the quadrature's halvings", _halvings),
)


def needed() -> bool:
    """Whether this process has yet to load the fused kernel (the one every default render runs)."""
    return not fused.compiled()


def warm(steps: tuple[tuple[str, Callable[[], None]], ...] = STEPS,
         starting: Callable[[str], None] = lambda name: None) -> Iterator[tuple[str, float]]:
    """Load or compile the kernels of ``steps``; ``starting(name)`` before each, (name, seconds) after."""
    for name, step in steps:
        starting(name)
        t0 = time.perf_counter()
        step()
        yield name, time.perf_counter() - t0
