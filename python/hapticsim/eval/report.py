"""The study's tables (paper Tables 2-5) and figures (Figs. 6-9).

Tables, as in the paper's Sec. 5 (100 trials per run and condition): columns ``RL`` (the RL baseline,
position observations), ``Base`` (the group's PPO-only baseline), then the group's runs ``1..N`` (natural
order of the run names); rows ``Run`` (the run name), ``Successes``, ``Mean`` (mean episode length of the
successful trials, policy steps) and ``STD err`` (its standard error).

* Table 2: force group, condition 1 (inner pipe randomization)
* Table 3: visual group, condition 1 (printed as a second "Table 4" in the paper; its text calls it Table 3)
* Table 4: force group, condition 2 (target randomization)
* Table 5: visual group, condition 2

Groups (``group_of`` values): ``force``, ``visual``, ``rl`` (also ``rl_baseline``), ``force_baseline``,
``visual_baseline`` (``-`` and ``_`` are interchangeable).

Figures: Fig. 6 all reward curves (force green, visual red, RL baseline black dotted, force baseline purple
solid, visual baseline purple dashed), Fig. 7 per-group mean with the 25-75 % band, Figs. 8 and 9 box
plots of the successful episode lengths per run in conditions 1 and 2.
"""

from __future__ import annotations

import csv
import math
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hapticsim.errors import ArtifactError, UsageError
from hapticsim.eval.evaluate import EvalResult

TABLES = {  # number -> (group, condition, title)
    2: ("force", 1, "Test results of inner pipe randomization (condition 1) for the force group"),
    3: ("visual", 1, "Test results of inner pipe randomization (condition 1) for the visual group"),
    4: ("force", 2, "Test results of target randomization (condition 2) for the force group"),
    5: ("visual", 2, "Test results of target randomization (condition 2) for the visual group"),
}
GROUP_STYLE: dict[str, dict[str, Any]] = {  # Fig. 6
    "force": {"color": "tab:green", "linestyle": "-", "linewidth": 0.9, "alpha": 0.8},
    "visual": {"color": "tab:red", "linestyle": "-", "linewidth": 0.9, "alpha": 0.8},
    "rl": {"color": "black", "linestyle": ":", "linewidth": 1.8},
    "force_baseline": {"color": "purple", "linestyle": "-", "linewidth": 1.8},
    "visual_baseline": {"color": "purple", "linestyle": "--", "linewidth": 1.8},
}
ROWS = ("Run", "Successes", "Mean", "STD err")


def normalize_group(group: str) -> str:
    g = str(group).strip().lower().replace("-", "_").replace(" ", "_")
    if g in ("rl_baseline", "rl"):
        return "rl"
    if g not in GROUP_STYLE:
        raise UsageError(f"group: expected one of {sorted(GROUP_STYLE)}, got {group!r}")
    return g


def _natural_key(name: str) -> list[Any]:
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", name)]


def _runs_of(group_of: Mapping[str, str], group: str) -> list[str]:
    return sorted((r for r, g in group_of.items() if normalize_group(g) == group), key=_natural_key)


def _fmt(value: float, digits: int) -> str:
    return "-" if value is None or (isinstance(value, float) and math.isnan(value)) else f"{value:.{digits}f}"


def _condition_result(by_condition: Mapping[Any, EvalResult], condition: int) -> EvalResult | None:
    for key, result in by_condition.items():
        if str(key) == str(condition):
            return result
    return None


def table_columns(results: Mapping[str, Mapping[Any, EvalResult]], group_of: Mapping[str, str], group: str,
                  condition: int) -> list[tuple[str, str, EvalResult | None]]:
    """(label, run name, result) per column: RL baseline(s), the group's baseline(s), then runs 1..N."""
    cols: list[tuple[str, str, EvalResult | None]] = []
    for base_group, label in (("rl", "RL"), (f"{group}_baseline", "Base")):
        runs = _runs_of(group_of, base_group)
        for k, run in enumerate(runs):
            cols.append((label if len(runs) == 1 else f"{label} {k + 1}", run,
                         _condition_result(results.get(run, {}), condition)))
    for k, run in enumerate(_runs_of(group_of, group)):
        cols.append((str(k + 1), run, _condition_result(results.get(run, {}), condition)))
    return cols


def table_rows(columns: list[tuple[str, str, EvalResult | None]]) -> list[list[str]]:
    """Header row (Trial, labels...) then the ROWS, as strings."""
    header = ["Trial"] + [label for label, _, _ in columns]
    run = ["Run"] + [name for _, name, _ in columns]
    succ = ["Successes"] + [("-" if r is None else str(r.successes)) for _, _, r in columns]
    mean = ["Mean"] + [("-" if r is None else _fmt(r.mean_length, 1)) for _, _, r in columns]
    err = ["STD err"] + [("-" if r is None else _fmt(r.stderr_length, 2)) for _, _, r in columns]
    return [header, run, succ, mean, err]


def write_tables(results: Mapping[str, Mapping[Any, EvalResult]], group_of: Mapping[str, str],
                 out_dir: str | os.PathLike[str]) -> dict[int, tuple[Path, Path]]:
    """Write Tables 2-5 as ``table{n}_{group}_condition{c}.csv``/``.md`` plus ``results.csv`` (one row per
    run and condition); returns {table number: (csv path, md path)}."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written: dict[int, tuple[Path, Path]] = {}
    for number, (group, condition, title) in TABLES.items():
        rows = table_rows(table_columns(results, group_of, group, condition))
        stem = out / f"table{number}_{group}_condition{condition}"
        csv_path, md_path = stem.with_suffix(".csv"), stem.with_suffix(".md")
        with csv_path.open("w", newline="") as f:
            csv.writer(f).writerows(rows)
        trials = sorted({r.trials for by_c in results.values() for c, r in by_c.items() if str(c) == str(condition)})
        note = f" ({', '.join(map(str, trials))} trials each)" if trials else ""
        lines = [f"**Table {number}.** {title}{note}.", "",
                 "| " + " | ".join(rows[0]) + " |", "|" + "---|" * len(rows[0])]
        lines += ["| " + " | ".join(row) + " |" for row in rows[1:]]
        md_path.write_text("\n".join(lines) + "\n")
        written[number] = (csv_path, md_path)
    with (out / "results.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "group", "condition", "trials", "successes", "success_rate", "mean_length",
                    "stderr_length"])
        for run in sorted(results, key=_natural_key):
            for condition, r in results[run].items():
                w.writerow([run, normalize_group(group_of[run]) if run in group_of else "", condition, r.trials,
                            r.successes, f"{r.success_rate:.4f}", _fmt(r.mean_length, 3), _fmt(r.stderr_length, 4)])
    return written


def format_table(results: Mapping[str, Mapping[Any, EvalResult]]) -> str:
    """A plain-text summary (one line per run and condition) for the command line."""
    lines = [f"{'run':<28} {'cond':>4} {'succ':>9} {'mean len':>9} {'stderr':>8}"]
    for run in sorted(results, key=_natural_key):
        for condition, r in results[run].items():
            lines.append(f"{run:<28} {condition!s:>4} {r.successes:>4}/{r.trials:<4} "
                         f"{_fmt(r.mean_length, 1):>9} {_fmt(r.stderr_length, 2):>8}")
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------- curves
def read_curve(path: str | os.PathLike[str]) -> tuple[np.ndarray, np.ndarray]:
    """(step, reward) arrays from a run's ``episodes.csv`` (columns step, reward, length, success)."""
    steps: list[float] = []
    rewards: list[float] = []
    with Path(path).open(newline="") as f:
        reader = csv.DictReader(f)
        if reader.fieldnames is None or not {"step", "reward"} <= set(reader.fieldnames):
            raise ArtifactError(f"{path}: expected columns step and reward, got {reader.fieldnames}")
        for row in reader:
            steps.append(float(row["step"]))
            rewards.append(float(row["reward"]))
    order = np.argsort(np.asarray(steps), kind="stable")
    return np.asarray(steps)[order], np.asarray(rewards)[order]


def _as_curve(curve: Any) -> tuple[np.ndarray, np.ndarray]:
    if isinstance(curve, (str, os.PathLike)):
        return read_curve(curve)
    if isinstance(curve, tuple) and len(curve) == 2:
        return np.asarray(curve[0], dtype=float), np.asarray(curve[1], dtype=float)
    return np.asarray(curve["step"], dtype=float), np.asarray(curve["reward"], dtype=float)


def running_mean(values: np.ndarray, window: int) -> np.ndarray:
    """Trailing running mean (the first points average what is there)."""
    v: np.ndarray = np.array(values, dtype=float)  # a copy
    if v.size == 0 or window <= 1:
        return v
    c = np.cumsum(np.insert(v, 0, 0.0))
    idx = np.arange(1, v.size + 1)
    lo = np.maximum(0, idx - window)
    averaged: np.ndarray = (c[idx] - c[lo]) / (idx - lo)
    return averaged


def smooth_curve(step: np.ndarray, reward: np.ndarray, window: int | None = None) -> tuple[np.ndarray, np.ndarray]:
    w = window if window is not None else max(1, len(reward) // 20)
    return np.asarray(step, dtype=float), running_mean(reward, w)


def group_band(curves: list[tuple[np.ndarray, np.ndarray]], points: int = 200
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Common step grid (over the range all curves cover), mean, 25th and 75th percentile."""
    curves = [(s, r) for s, r in curves if len(s) > 0]
    if not curves:
        empty = np.zeros(0)
        return empty, empty, empty, empty
    lo = max(float(s[0]) for s, _ in curves)
    hi = min(float(s[-1]) for s, _ in curves)
    grid = np.linspace(lo, hi, points) if hi > lo else np.array([lo])
    stack = np.stack([np.interp(grid, s, r) for s, r in curves])
    return grid, stack.mean(axis=0), np.percentile(stack, 25, axis=0), np.percentile(stack, 75, axis=0)


# --------------------------------------------------------------------------------------------- figures
def write_figures(curves: Mapping[str, Any], results: Mapping[str, Mapping[Any, EvalResult]],
                  group_of: Mapping[str, str], out_dir: str | os.PathLike[str],
                  smooth_window: int | None = None) -> dict[int, Path]:
    """Write ``fig6_reward_curves.png``, ``fig7_group_distribution.png``, ``fig8_lengths_condition1.png`` and
    ``fig9_lengths_condition2.png``; ``curves``: run -> (step, reward) / mapping with those keys / a path to
    episodes.csv. Returns {figure number: path}."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    smoothed = {run: smooth_curve(*_as_curve(c), window=smooth_window) for run, c in curves.items()}
    written: dict[int, Path] = {}

    # Fig. 6: every run's reward curve.
    fig, ax = plt.subplots(figsize=(8, 5))
    labelled: set[str] = set()
    order = ["force", "visual", "force_baseline", "visual_baseline", "rl"]
    for group in order:
        for run in _runs_of(group_of, group):
            if run not in smoothed:
                continue
            s, r = smoothed[run]
            ax.plot(s, r, label=None if group in labelled else group.replace("_", " "), **GROUP_STYLE[group])
            labelled.add(group)
    ax.set_xlabel("environment step")
    ax.set_ylabel("episode reward (running mean)")
    ax.set_title("Fig. 6: training results of all runs")
    if labelled:
        ax.legend(loc="lower right")
    ax.grid(alpha=0.3)
    written[6] = out / "fig6_reward_curves.png"
    fig.savefig(written[6], dpi=100, bbox_inches="tight")
    plt.close(fig)

    # Fig. 7: per-group mean and 25-75 % band.
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5), sharey=True)
    for ax, group in zip(axes, ("force", "visual"), strict=True):
        runs = [run for run in _runs_of(group_of, group) if run in smoothed]
        grid, mean, q25, q75 = group_band([smoothed[run] for run in runs])
        if grid.size:
            ax.fill_between(grid, q25, q75, color=GROUP_STYLE[group]["color"], alpha=0.3, label="25-75 %")
            ax.plot(grid, mean, color="red" if group == "force" else "darkred", linewidth=2, label="mean")
            ax.legend(loc="lower right")
        else:
            ax.text(0.5, 0.5, "no runs", ha="center", va="center", transform=ax.transAxes)
        ax.set_title(f"{group} group ({len(runs)} runs)")
        ax.set_xlabel("environment step")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("episode reward (running mean)")
    fig.suptitle("Fig. 7: distribution of the training curves")
    written[7] = out / "fig7_group_distribution.png"
    fig.savefig(written[7], dpi=100, bbox_inches="tight")
    plt.close(fig)

    # Figs. 8 and 9: successful episode lengths per run.
    for number, condition in ((8, 1), (9, 2)):
        fig, axes = plt.subplots(1, 2, figsize=(12, 4.5), sharey=True)
        for ax, group in zip(axes, ("force", "visual"), strict=True):
            cols = table_columns(results, group_of, group, condition)
            data = [np.asarray(r.lengths_success if r is not None else [], dtype=float) for _, _, r in cols]
            labels = [label for label, _, _ in cols]
            if cols:
                box = ax.boxplot(data, patch_artist=True)
                ax.set_xticks(range(1, len(labels) + 1), labels, rotation=0)
                for patch, label in zip(box["boxes"], labels, strict=True):
                    kind = ("rl" if label.startswith("RL")
                            else f"{group}_baseline" if label.startswith("Base") else group)
                    patch.set_facecolor(GROUP_STYLE[kind]["color"])
                    patch.set_alpha(0.5)
            else:
                ax.text(0.5, 0.5, "no runs", ha="center", va="center", transform=ax.transAxes)
            ax.set_title(f"{group} group, condition {condition}")
            ax.set_xlabel("run")
            ax.grid(alpha=0.3, axis="y")
        axes[0].set_ylabel("episode length of successful trials (steps)")
        fig.suptitle(f"Fig. {number}: successful episode lengths, condition {condition}")
        written[number] = out / f"fig{number}_lengths_condition{condition}.png"
        fig.savefig(written[number], dpi=100, bbox_inches="tight")
        plt.close(fig)
    return written
