"""Training-time mask sampling: which bodies each pedestrian must track, switching over time.

Per environment a mask is drawn from a mix of the paper's settings (none, upper body, arms, a
single arm, head, whole body) and random subsets, and redrawn every few seconds, so one policy
learns every combination. Frames where the reference shows composited content keep at least the
content's bodies masked.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pacer_plus_core import conventions as cv

_PRESETS = {
    "none": np.zeros(cv.NUM_BODIES, dtype=bool),
    **{p.value: np.array(cv.body_part_mask(p)) for p in cv.BodyPart},
}


@dataclass(frozen=True)
class MaskSampler:
    """Mask mix and switching interval.

    Attributes:
        probs: probability of each preset name (``none``, body-part presets) and ``random``.
        switch_range: seconds between mask changes, drawn uniformly.
    """

    probs: tuple[tuple[str, float], ...] = (
        ("none", 0.15), ("upper", 0.2), ("arms", 0.1), ("left_arm", 0.1), ("right_arm", 0.1), ("head", 0.05),
        ("whole", 0.15), ("random", 0.15),
    )  # fmt: skip
    switch_range: tuple[float, float] = (2.0, 5.0)

    def draw(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """``(n, 24)`` masks."""
        names = [k for k, _ in self.probs]
        p = np.array([v for _, v in self.probs])
        picks = rng.choice(len(names), size=n, p=p / p.sum())
        out = np.zeros((n, cv.NUM_BODIES), dtype=bool)
        for i, k in enumerate(picks):
            if names[k] == "random":
                out[i] = rng.random(cv.NUM_BODIES) < rng.uniform(0.2, 0.8)
            else:
                out[i] = _PRESETS[names[k]]
        return out

    def next_switch(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Control steps until the next change, ``(n,)``."""
        lo, hi = self.switch_range
        return np.rint(rng.uniform(lo, hi, size=n) * cv.CONTROL_HZ).astype(np.int64)
