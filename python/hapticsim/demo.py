"""The contact demo: a scripted insertion through every contact phase, printed as tables.

It runs the full haptic contact-force step (FCL contacts, ray-cast normals, Eq. 1-3, 7-9) at 1 kHz
along ``hapticsim.scripted.scripted_insertion`` and reports per phase and per contact event.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from hapticsim import _core
from hapticsim.scripted import scripted_insertion


def run_demo(press_mm: float = 0.2, out_csv: Path | None = None) -> dict[str, np.ndarray]:
    """Run the scripted insertion and print its tables; optionally write the per-tick trace as CSV."""
    if not np.isfinite(press_mm) or press_mm <= 0.0 or press_mm > 2.0:
        raise ValueError(f"press_mm: must be in (0, 2] mm, got {press_mm}")
    scene = _core.PipeScene()
    step = _core.HapticStep(scene)
    poses, segments = scripted_insertion(scene, press_m=press_mm * 1e-3)
    run = step.run(_core.HapticStepState(), np.eye(4), poses)
    trace = {key: np.asarray(getattr(run, key)) for key in (*run._fields, "step_ns")}
    # Success (the pad touched) ends the insertion, as it ends an episode: drop the ticks after it.
    if trace["pad_contact"].any():
        end = int(np.argmax(trace["pad_contact"])) + 1
        trace = {key: value[:end] for key, value in trace.items()}
        poses = poses[:end]

    n = len(poses)
    reward_params = _core.RewardParams()
    reward_params.max_steps = n
    fn = np.linalg.norm(trace["normal_force_n"], axis=1)
    ff = np.linalg.norm(trace["friction_force_n"], axis=1)
    fr = np.linalg.norm(trace["rendered_force_n"], axis=1)
    rewards = np.zeros(n)
    for i in range(n):
        prev_n = trace["normal_force_n"][i - 1] if i > 0 else np.zeros(3)
        prev_f = trace["friction_force_n"][i - 1] if i > 0 else np.zeros(3)
        rewards[i] = _core.step_reward(
            reward_params,
            normal_n=trace["normal_force_n"][i],
            friction_n=trace["friction_force_n"][i],
            previous_normal_n=prev_n,
            previous_friction_n=prev_f,
            success=bool(trace["pad_contact"][i]),
        )
    phase_of_tick = np.concatenate([[k] * s.ticks for k, s in enumerate(segments)])[:n]

    print(f"Scripted insertion: {n} ticks at 1 kHz, pressing {press_mm:.2f} mm into each surface it touches")
    print(f"Scene: bore radius {scene.outer_bore_radius_m * 1e3:.1f} mm, inner pipe radius "
          f"{scene.inner_outer_radius_m * 1e3:.1f} mm, clearance {scene.radial_clearance_m * 1e3:.1f} mm, "
          f"pad at {scene.params.pad_depth_m:.2f} m\n")
    header = (f"{'phase':<38} {'ticks':>5} {'contact':>7} {'depth mm':>8} {'|Fn| N':>8} {'|Ff| N':>8} "
              f"{'|F1| N':>8} {'reward':>8}")
    print(header)
    print("-" * len(header))
    for k, seg in enumerate(segments):
        sel = phase_of_tick == k
        if not sel.any():
            continue
        coll = trace["in_collision"][sel]
        print(f"{seg.name:<38} {int(sel.sum()):>5} {int(coll.sum()):>7} {trace['depth_m'][sel].max() * 1e3:>8.3f} "
              f"{fn[sel].max():>8.2f} {ff[sel].max():>8.2f} {fr[sel].max():>8.2f} {rewards[sel].sum():>8.4f}")
    print("(|Fn|, |Ff|: peak normal and friction force of Eq. 9; |F1|: peak rendered force of Eq. 1)\n")

    print(f"{'tick':>5} {'event':<9} {'phase':<38} {'depth mm':>8} {'normal (est.)':>24} {'|Fn| N':>8} {'|Ff| N':>8}")
    coll = trace["in_collision"]
    pad = trace["pad_contact"]
    for i in range(n):
        was = bool(coll[i - 1]) if i > 0 else False
        event = "onset" if coll[i] and not was else "release" if was and not coll[i] else None
        if pad[i] and (i == 0 or not pad[i - 1]):
            event = "pad"
        if event is None:
            continue
        nrm = trace["contact_normal_world"][i]
        nrm_s = f"({nrm[0]:+.3f},{nrm[1]:+.3f},{nrm[2]:+.3f})" if coll[i] else "-"
        print(f"{i:>5} {event:<9} {segments[phase_of_tick[i]].name:<38} {trace['depth_m'][i] * 1e3:>8.3f} "
              f"{nrm_s:>24} {fn[i]:>8.2f} {ff[i]:>8.2f}")
    success_tick = int(np.argmax(pad)) if pad.any() else -1
    print(f"\nsuccess: {'yes, pad touched at tick ' + str(success_tick) if success_tick >= 0 else 'no'}; "
          f"contact ticks {int(coll.sum())}/{n}; ray-normal fallbacks {int(trace['normal_fallback'].sum())}; "
          f"median step {np.median(trace['step_ns']) / 1e3:.1f} us")

    if out_csv is not None:
        out_csv.parent.mkdir(parents=True, exist_ok=True)
        with out_csv.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["tick", "phase", "in_collision", "delta_mov", "depth_m", "normal_x", "normal_y", "normal_z",
                        "fn_x", "fn_y", "fn_z", "ff_x", "ff_y", "ff_z", "f1_x", "f1_y", "f1_z", "reward"])
            for i in range(n):
                w.writerow([i, segments[phase_of_tick[i]].name, int(coll[i]), int(trace["delta_mov"][i]),
                            f"{trace['depth_m'][i]:.9g}", *(f"{v:.9g}" for v in trace["contact_normal_world"][i]),
                            *(f"{v:.9g}" for v in trace["normal_force_n"][i]),
                            *(f"{v:.9g}" for v in trace["friction_force_n"][i]),
                            *(f"{v:.9g}" for v in trace["rendered_force_n"][i]), f"{rewards[i]:.9g}"])
        print(f"per-tick trace written to {out_csv}")
    trace["reward"] = rewards
    return trace
