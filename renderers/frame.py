"""The result of a render: an image, its chamber map, and what produced them."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .scene.model import Scene

if TYPE_CHECKING:  # only for the annotation: the effects analysis sits above the Frame
    from .effects.analysis import EffectsReport


@dataclass(frozen=True, eq=False)
class Frame:
    """``image`` is (H, W, 3) float64 in [0, 1]; ``chambers`` is (H, W) int64 (:mod:`renderers.formulas.chambers`).

    ``options`` are the options the renderer ran with (for the symbolic
    renderer ``options["backend"]`` says which backend ran); ``stats`` holds
    what it measured about itself (NaN pixels before clipping, hit and shadow
    tests evaluated, compile seconds); ``effects`` the effects analysis when
    the renderer ran one.
    """

    image: np.ndarray
    chambers: np.ndarray
    scene: Scene
    method: str
    options: Mapping[str, Any] = field(default_factory=dict)
    stats: Mapping[str, Any] = field(default_factory=dict)
    effects: EffectsReport | None = None

    @property
    def width(self) -> int:
        return int(self.chambers.shape[1])

    @property
    def height(self) -> int:
        return int(self.chambers.shape[0])

    @property
    def backend(self) -> str | None:
        """The backend that ran (symbolic renderer), else None."""
        return self.options.get("backend")
