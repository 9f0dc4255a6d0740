"""Probe: does a policy use its reference preview? (session 18)

Runs the standard suite falls-only twice per case: as it is, and with the ``preview`` block held at
the normaliser's mean (the network then sees "no information" there). Prints each case's frames
alive and the mean |action change| the preview makes on the first rollout's states.

    python training/probes/preview_ablation.py POLICY [REPEATS]
"""

import sys

import numpy as np

from pacer_plus_core import evaluation as ev
from pacer_plus_core.policy import Policy


class Blind:
    """The policy with its preview inputs replaced by their running mean."""

    def __init__(self, policy: Policy) -> None:
        self.policy = policy
        width = 11 * len(policy.ref_preview)
        self.cols = slice(-width, None)
        self.mean = policy.model.norm.mean[-width:].numpy().astype(np.float32)
        self.diffs: list[float] = []

    def __call__(self, obs):
        blind = np.array(obs, dtype=np.float32, copy=True)
        blind[:, self.cols] = self.mean
        out = self.policy(blind)
        self.diffs.append(float(np.abs(out - self.policy(obs)).mean()))
        return out

    def __getattr__(self, name):
        return getattr(self.policy, name)


def main():
    policy = Policy(sys.argv[1])
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 1
    if not policy.ref_preview:
        raise SystemExit(f"{sys.argv[1]} has no reference preview")
    blind = Blind(policy)
    tot = np.zeros(2)
    print("case                  with  blind  |da| (blind vs with, on the blind rollout)")
    for case in ev.load_suite("standard"):
        a = np.mean([ev.run_case(case, policy, stops="falls", repeat=k)["frames"] for k in range(repeats)])
        blind.diffs.clear()
        b = np.mean([ev.run_case(case, blind, stops="falls", repeat=k)["frames"] for k in range(repeats)])
        tot += a, b
        print(f"{case.name:20s} {a:6.0f} {b:6.0f}  {np.mean(blind.diffs):.4f}", flush=True)
    print(f"mean frames: with {tot[0] / 9:.1f}  blind {tot[1] / 9:.1f}")


if __name__ == "__main__":
    main()
