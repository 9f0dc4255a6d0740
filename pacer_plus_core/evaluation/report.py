"""Evaluation reports: plots and the markdown table (the assist disclosed under it)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pacer_plus_core import conventions as cv
from pacer_plus_core.evaluation.suite import PARTS


def strip_series(report: dict) -> dict:
    """The report without the raw per-frame series (for JSON output)."""
    return {**report, "cases": [{k: v for k, v in r.items() if k != "_series"} for r in report["cases"]]}


def plot_report(report: dict, out: Path) -> list[Path]:
    """PNG plots: trajectory overlays of every case and mean per-joint error."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib import pyplot as plt

    rows = [r for r in report["cases"] if "_series" in r]
    paths = []
    if not rows:
        return paths
    cols = min(3, len(rows))
    nrows = (len(rows) + cols - 1) // cols
    fig, axes = plt.subplots(nrows, cols, figsize=(4 * cols, 3.6 * nrows), squeeze=False)
    for ax, r in zip(axes.flat, rows, strict=False):
        s = r["_series"]
        ax.plot(*s["target_xy"].T, "k--", lw=1, label="trajectory")
        ax.plot(*s["root_xy"].T, "r-", lw=1.5, label="pelvis")
        ax.set_title(f"{r['case']} ({'ok' if r['success'] else 'failed'})", fontsize=9)
        ax.set_aspect("equal", adjustable="datalim")
    for ax in list(axes.flat)[len(rows):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    paths.append(out / "trajectories.png")
    fig.savefig(paths[-1], dpi=90)
    plt.close(fig)
    err = np.mean([list(r["joint_error_mm"].values()) for r in rows], axis=0)
    fig, ax = plt.subplots(figsize=(9, 3))
    ax.bar(range(len(err)), err)
    ax.set_xticks(range(len(err)), cv.BODY_NAMES, rotation=70, fontsize=7)
    ax.set_ylabel("mean error (mm)")
    fig.tight_layout()
    paths.append(out / "joint_error.png")
    fig.savefig(paths[-1], dpi=90)
    plt.close(fig)
    return paths


def markdown_table(report: dict) -> str:
    """The aggregate and per-case table as markdown."""
    a = report["aggregate"]

    def f(v):
        return "-" if v is None else f"{v:.3f}" if isinstance(v, float) else str(v)

    lines = ["| case | success | traj err (m) | MPJPE whole/upper/L/R (mm) | FS (mm) | FL (mm) | frames (ended by) |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    for r in report["cases"]:
        if "error" in r:
            lines.append(f"| {r['case']} | error: {r['error']} | | | | | |")
            continue
        mp = "/".join(f(r["mpjpe_mm"][p]) for p in PARTS)
        end = f"{r['frames']}/{r['frames_planned']}" + (f" ({r['ended_by']})" if r.get("ended_by") else "")
        name = r["case"] + (f" #{r['repeat']}" if "repeat" in r else "")
        cells = [name, str(r["success"]), f(r["traj_error_m"]), mp, f(r["fs_mm"]), f(r["fl_mm"]), end]
        lines.append("| " + " | ".join(cells) + " |")
    mp = "/".join(f(a["mpjpe_mm"][p]) for p in PARTS)
    frames = "" if a.get("frames_mean") is None else f"mean {a['frames_mean']:.1f}"
    cells = ["**all**", f(a["success_rate"]), f(a["traj_error_m"]), mp, f(a["fs_mm"]), f(a["fl_mm"]), frames]
    lines.append("| " + " | ".join(cells) + " |")
    if a.get("penetration_mm") is not None:
        lines.append("")
        lines.append(f"Mean ground penetration of the lowest sole point: {a['penetration_mm']:.2f} mm.")
    if report.get("physics"):
        ph = report["physics"]
        lines.append("")
        lines.append(f"Physics: {ph['substeps'] * cv.CONTROL_HZ:g} Hz, contact time constant "
                     f"{ph['contact_timeconst']:g} s (refsafe {'on' if ph['refsafe'] else 'off'}), as the policy "
                     "file records.")  # fmt: skip
    if report.get("assist"):
        def g(key, fmt):
            return "-" if a.get(key) is None else format(a[key], fmt)

        lines.append("")
        boost = f", {report['assist_boost']:g} near a fall" if report.get("assist_boost") else ""
        lines.append(f"Assisted: assist scale {report['assist']:g}{boost}; pelvis force mean "
                     f"{g('assist_force_n', '.1f')} N "
                     f"({g('assist_force_bw', '.1%')} of body weight), p95 {g('assist_force_p95_n', '.1f')} N, "
                     f"peak {g('assist_force_peak_n', '.1f')} N, above 5 % of body weight in "
                     f"{g('assist_duty', '.1%')} of frames; pelvis torque mean {g('assist_torque_nm', '.1f')} N·m, "
                     f"peak {g('assist_torque_peak_nm', '.1f')} N·m (not unassisted physics).")  # fmt: skip
    if report.get("stops") == "falls":
        lines.append("")
        lines.append("Stops: falls only (tracking and trajectory bounds off; success = no fall and PHC's 0.5 m mean "
                     "rule). Not the standard suite's result.")  # fmt: skip
    return "\n".join(lines)
