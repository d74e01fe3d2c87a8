"""Force trace of a demonstration as a PNG: |F_normal|, |F_friction|, the rendered feedback peak per step
and the insertion depth, against time. matplotlib when installed (Agg backend), else a Pillow drawing."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from hapticsim.demos.dataset import Demonstration


def _traces(demo: Demonstration) -> tuple[np.ndarray, dict[str, np.ndarray], np.ndarray, np.ndarray]:
    a = demo.arrays
    t = np.asarray(a["time_s"], dtype=np.float64)
    forces = {
        "|F_normal| (N)": np.linalg.norm(a["normal_force_n"], axis=1),
        "|F_friction| (N)": np.linalg.norm(a["friction_force_n"], axis=1),
        "feedback peak (N)": np.r_[0.0, a["feedback_peak_n"]],  # step k's peak shown at its end time
    }
    return t, forces, t, np.asarray(a["depth_m"], dtype=np.float64)


def plot_forces(demo: Demonstration, path: str | os.PathLike[str]) -> Path:
    """Write the force trace of `demo` to `path` (PNG) and return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        import matplotlib
    except ImportError:
        _plot_pillow(demo, path)
        return path
    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure

    t, forces, td, depth = _traces(demo)
    fig = Figure(figsize=(8, 5), dpi=100)
    ax_f, ax_d = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    for label, values in forces.items():
        ax_f.plot(t, values, label=label, linewidth=1.0)
    ax_f.set_ylabel("force (N)")
    ax_f.legend(loc="upper left", fontsize=8)
    ax_f.grid(alpha=0.3)
    status = "success" if demo.success else "no success"
    ax_f.set_title(f"{demo.name}: {demo.length} steps, {status}")
    ax_d.plot(td, depth, color="k", linewidth=1.0)
    ax_d.set_ylabel("depth (m)")
    ax_d.set_xlabel("time (s)")
    ax_d.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, format="png")
    return path


def _plot_pillow(demo: Demonstration, path: Path, width: int = 800, height: int = 500) -> None:
    from PIL import Image, ImageDraw

    t, forces, _, depth = _traces(demo)
    image = Image.new("RGB", (width, height), "white")
    draw = ImageDraw.Draw(image)
    colors = [(31, 119, 180), (255, 127, 14), (44, 160, 44)]
    left, right = 60, width - 20
    panels = [(30, int(height * 0.62)), (int(height * 0.70), height - 30)]
    span = max(float(t[-1] - t[0]), 1e-9)

    def xs(values: np.ndarray) -> np.ndarray:
        return np.asarray(left + (values - t[0]) / span * (right - left))

    def series(top: int, bottom: int, ys: np.ndarray, lo: float, hi: float, color: tuple[int, int, int]) -> None:
        scale = max(hi - lo, 1e-12)
        py = bottom - (ys - lo) / scale * (bottom - top)
        draw.line(list(zip(xs(t).tolist(), py.tolist(), strict=True)), fill=color, width=1)

    top, bottom = panels[0]
    draw.rectangle([left, top, right, bottom], outline="black")
    hi = max(max(float(np.max(v)) for v in forces.values()), 1e-9)
    for (label, values), color, k in zip(forces.items(), colors, range(3), strict=True):
        series(top, bottom, values, 0.0, hi, color)
        draw.text((left + 5, top + 5 + 12 * k), label, fill=color)
    draw.text((5, top), f"{hi:.0f} N", fill="black")
    draw.text((left, 10), f"{demo.name}: {demo.length} steps, {'success' if demo.success else 'no success'}",
              fill="black")
    top, bottom = panels[1]
    draw.rectangle([left, top, right, bottom], outline="black")
    series(top, bottom, depth, float(np.min(depth)), float(np.max(depth)), (0, 0, 0))
    draw.text((left + 5, top + 5), "depth (m)", fill="black")
    draw.text((left, height - 20), f"time 0 .. {span:.2f} s", fill="black")
    image.save(path, format="PNG")
