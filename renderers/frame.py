"""The result of a render: an image, its chamber map, and what produced them."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .scene import Scene


@dataclass(frozen=True, eq=False)
class Frame:
    """``image`` is (H, W, 3) float64 in [0, 1]; ``chambers`` is (H, W) int32.

    ``stats`` holds what the renderer measured about itself (for example the
    number of NaN pixels before clipping); ``effects`` the effects analysis
    when the renderer ran one.
    """

    image: np.ndarray
    chambers: np.ndarray
    scene: Scene
    method: str
    options: Mapping[str, Any] = field(default_factory=dict)
    stats: Mapping[str, Any] = field(default_factory=dict)
    effects: Any = None

    @property
    def width(self) -> int:
        return int(self.chambers.shape[1])

    @property
    def height(self) -> int:
        return int(self.chambers.shape[0])
