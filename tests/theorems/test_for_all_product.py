"""Cell 8(a)'s finding holds as measured: linear swell, the monolith's slope far above the staged one, CSE equalizes."""

from __future__ import annotations

import numpy as np

from theorems import for_all_product


def test_the_swell_is_linear_and_cse_takes_the_monolith_back_to_the_staged_size():
    rows = for_all_product.swell(5)
    for key in ("monolithic", "staged", "monolithic_cse", "staged_cse"):
        steps = np.diff([r[key] for r in rows])
        assert steps.max() - steps.min() <= 2, f"{key} does not grow linearly in k: {steps}"
    slope = {key: rows[-1][key] - rows[-2][key] for key in ("monolithic", "staged")}
    assert slope["monolithic"] > 3 * slope["staged"], slope
    assert all(r["monolithic_cse"] == r["staged_cse"] < r["staged"] < r["monolithic"] for r in rows), rows
