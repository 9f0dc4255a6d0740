"""Zero-action survival with the PD target range widened beyond the joint range (feed-forward unclipped)."""
import os
import sys

sys.path.insert(0, os.path.dirname(__file__))
from zero_survival import zero_action_survival  # noqa: E402


def widen(margin):
    def edit(m):
        m.actuator_ctrlrange[:, 0] -= margin
        m.actuator_ctrlrange[:, 1] += margin
    return edit


for margin in [float(x) for x in sys.argv[1:]] or [0.0, 0.2, 0.5, 1.0]:
    print(margin, zero_action_survival(widen(margin)), flush=True)
