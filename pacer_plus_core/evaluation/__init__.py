"""Evaluation suites: cases as YAML, the shipped ``standard`` suite, and running them.

A case fixes terrain (type, seed), trajectory (waypoints + speed, or a seeded generator), content
(library clip, text prompt or motion file), the tracked body part (preset or joint list, or
``confidence`` for a video-style random mask), start time and duration. ``run_suite`` plans each
case, then rolls it out with a policy in MuJoCo (or, with no policy, scores the kinematic planner
itself — the baseline the policy is compared with) and computes the metrics of
``pacer_plus_core.metrics``.
"""

from pacer_plus_core.evaluation.report import markdown_table, plot_report, strip_series
from pacer_plus_core.evaluation.run import (
    ASSIST_KEYS,
    REPEAT_HINGE_VEL_STD,
    STOPS,
    _trajectory,
    aggregate,
    assist_figures,
    case_env,
    distribution_metrics,
    plan_case,
    reference_features,
    run_case,
    run_suite,
)
from pacer_plus_core.evaluation.suite import PARTS, SUITES, Case, SuiteError, load_suite

__all__ = ["ASSIST_KEYS", "PARTS", "REPEAT_HINGE_VEL_STD", "STOPS", "SUITES", "Case", "SuiteError", "_trajectory",
           "aggregate", "assist_figures", "case_env", "distribution_metrics", "load_suite", "markdown_table",
           "plan_case", "plot_report", "reference_features", "run_case", "run_suite", "strip_series"]
