"""Environment benchmark: env steps/s and physics ticks/s, single env and batched VecEnv, per obs mode;
the sustained-wall-contact scene; the 6-DOF task (single env, and batched in sustained two-point wall contact
with a tilted pipe); the simulator's share of a 20k-step stable-baselines3 PPO run.

A physics tick is one 1 kHz haptic tick (contacts + Eq. 1 + integration); an env step is
``decision_period_ticks`` (20) ticks plus the observation (one ray-cast normal estimate when in
contact; the 64-ray visual sensor in visual mode). Everything runs on one core (num_threads=1,
torch.set_num_threads(1)). Last line: one JSON object.

Goals on the 2-core CI machines: >= 100,000 ticks/s batched in force mode in the wall-contact scene,
penetration <= 0.5 mm there, the environment <= 10 % of PPO's training wall time; the 6-DOF task >= 100,000
ticks/s batched on one core in sustained two-point wall contact with a tilted pipe (issue 13 §5).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from hapticsim.envs import Env6DConfig, EnvConfig, PipeInsertion6DEnv, PipeInsertionEnv
from hapticsim.envs.start_states import Start6D
from hapticsim.envs.vec_env import PipeInsertionVecEnv
from hapticsim.envs.vec_env_6d import PipeInsertion6DVecEnv

WALL_START = {"T_world_outer": np.eye(4), "inner_tip_position_m": np.array([0.2, 0.0, 0.0])}


def time_single(obs_mode: str, steps: int) -> float:
    env = PipeInsertionEnv(obs_mode=obs_mode, condition=1)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, 3))
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - t0)


def time_batched(obs_mode: str, n: int, steps: int) -> float:
    vec = PipeInsertionVecEnv(n, condition=1, obs_mode=obs_mode)
    vec.seed(0)
    vec.reset()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (steps, n, 3))
    t0 = time.perf_counter()
    for a in actions:
        vec.step(a)
    return steps * n / (time.perf_counter() - t0)


def wall_contact(n: int, steps: int) -> tuple[float, float, float]:
    """Inner pipe 0.2 m in, pressed sideways (+y) with 50 N and along the axis with 5 N.

    Returns (ticks/s while pressed, peak penetration including the impact (mm), steady penetration (mm)).
    """
    config = EnvConfig(obs_mode="force", condition="fixed", max_episode_steps=10**6)
    vec = PipeInsertionVecEnv(n, config=config)
    vec.set_options({"start": WALL_START})
    vec.reset()
    action = np.tile([5.0, 50.0, 0.0], (n, 1)) / config.max_action_force_n
    peak = 0.0
    for _ in range(10):  # fly to the wall and settle (0.2 s)
        _, _, _, infos = vec.step(action)
        peak = max(peak, max(info["max_depth_m"] for info in infos))
    steady = 0.0
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, _, infos = vec.step(action)
        steady = max(steady, max(info["max_depth_m"] for info in infos))
    elapsed = time.perf_counter() - t0
    ticks = steps * n * config.decision_period_ticks
    return ticks / elapsed, max(peak, steady) * 1e3, steady * 1e3


def time_single_6d(steps: int) -> float:
    """Env steps/s of one PipeInsertion6DEnv under random wrenches (condition 1, tilted starts)."""
    env = PipeInsertion6DEnv(condition=1)
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-1, 1, (steps, 6))
    t0 = time.perf_counter()
    for a in actions:
        _, _, terminated, truncated, _ = env.step(a)
        if terminated or truncated:
            env.reset()
    return steps / (time.perf_counter() - t0)


# The tilted pipe 0.2 m into the bore, its axis turned 1.1 deg about z (towards +y at the tip), coaxial start.
WALL_TILT_RAD = 0.02
WALL_START_6D = Start6D(np.eye(4), np.array([[np.cos(WALL_TILT_RAD), -np.sin(WALL_TILT_RAD), 0.0, 0.2],
                                             [np.sin(WALL_TILT_RAD), np.cos(WALL_TILT_RAD), 0.0, 0.0],
                                             [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]))
# 50 N sideways (+y) and 5 N along the axis at the tip, 5 N m about z turning the pipe further: the tip rests on
# the +y wall and the pipe's surface on the mouth's -y edge (two-point contact, as in a jam).
WALL_ACTION_6D = np.array([0.1, 1.0, 0.0, 0.0, 0.0, 1.0])


def wall_contact_6d(n: int, steps: int) -> tuple[float, float, float]:
    """N 6-DOF envs on one core in sustained two-point wall contact.

    Returns (ticks/s while pressed, the fraction of measured steps whose last tick had >= 2 contact points,
    peak penetration while pressed (mm)).
    """
    config = Env6DConfig(condition="fixed", max_episode_steps=10**6)
    vec = PipeInsertion6DVecEnv(n, config=config, num_threads=1)
    vec.set_options({"start": WALL_START_6D})
    vec.reset()
    action = np.tile(WALL_ACTION_6D, (n, 1))
    for _ in range(25):  # to the walls and settled (0.5 s)
        vec.step(action)
    two_point = 0
    depth = 0.0
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, _, infos = vec.step(action)
        two_point += sum(info["num_contacts"] >= 2 for info in infos)
        depth = max(depth, max(info["max_depth_m"] for info in infos))
    elapsed = time.perf_counter() - t0
    return steps * n * config.decision_period_ticks / elapsed, two_point / (steps * n), depth * 1e3


def ppo_share(total_steps: int) -> tuple[float, float]:
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger

    torch.set_num_threads(1)
    vec = PipeInsertionVecEnv(8, condition=1, obs_mode="force")
    spent = [0.0]
    original = vec.step_wait

    def timed_step_wait():  # type: ignore[no-untyped-def]
        t0 = time.perf_counter()
        out = original()
        spent[0] += time.perf_counter() - t0
        return out

    vec.step_wait = timed_step_wait  # type: ignore[method-assign]
    model = PPO("MlpPolicy", vec, n_steps=256, batch_size=128, n_epochs=3, learning_rate=3e-4,
                policy_kwargs={"net_arch": [128, 128]}, seed=0, device="cpu", verbose=0)
    model.set_logger(Logger(None, []))  # no output (SB3's default logger would create a $TMPDIR/SB3-* folder)
    t0 = time.perf_counter()
    model.learn(total_timesteps=total_steps)
    total = time.perf_counter() - t0
    return spent[0] / total, total_steps / total


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=400, help="env steps per measurement and env")
    parser.add_argument("--ppo-steps", type=int, default=20000)
    parser.add_argument("--only-6d", action="store_true", help="only the 6-DOF rows (no 3-DOF rows, no PPO)")
    args = parser.parse_args()
    ticks_per_step = EnvConfig().decision_period_ticks
    print(f"{'mode':<9} {'setup':<12} {'env steps/s':>12} {'ticks/s':>12}")
    rate_6d = time_single_6d(max(50, args.steps // 2))
    print(f"{'6-DOF':<9} {'single':<12} {rate_6d:>12.0f} {rate_6d * ticks_per_step:>12.0f}")
    wall6_ticks, wall6_two_point, wall6_depth = wall_contact_6d(64, max(10, args.steps // 16))
    print(f"{'6-DOF':<9} {'wall N=64':<12} {wall6_ticks / ticks_per_step:>12.0f} {wall6_ticks:>12.0f}   "
          f"(tilted pipe in two-point wall contact: 50 N sideways, 5 N axial, 5 N m; {wall6_two_point * 100:.0f} % "
          f"of steps with >= 2 contact points, penetration {wall6_depth:.3f} mm peak)")
    six = {"ticks_per_s_6d_single": round(rate_6d * ticks_per_step), "ticks_per_s_6d_wall_contact": round(wall6_ticks),
           "wall_contact_6d_two_point_fraction": round(wall6_two_point, 4),
           "wall_contact_6d_penetration_mm": round(wall6_depth, 4)}
    if args.only_6d:
        print(json.dumps(six))
        return
    rows: dict[tuple[str, str], float] = {}
    for mode in ("force", "visual", "position"):
        rate = time_single(mode, args.steps)
        rows[(mode, "single")] = rate
        print(f"{mode:<9} {'single':<12} {rate:>12.0f} {rate * ticks_per_step:>12.0f}")
        for n in (1, 16, 64):
            rate = time_batched(mode, n, max(20, args.steps // max(1, n // 4)))
            rows[(mode, f"batch N={n}")] = rate
            print(f"{mode:<9} {f'batch N={n}':<12} {rate:>12.0f} {rate * ticks_per_step:>12.0f}")
    wall_ticks, wall_depth, wall_steady = wall_contact(64, max(20, args.steps // 8))
    print(f"{'force':<9} {'wall N=64':<12} {wall_ticks / ticks_per_step:>12.0f} {wall_ticks:>12.0f}   "
          f"(sustained wall contact: 50 N sideways, 5 N axial; penetration {wall_steady:.3f} mm held, "
          f"{wall_depth:.3f} mm peak at impact)")
    share, ppo_rate = ppo_share(args.ppo_steps)
    print(f"PPO {args.ppo_steps} steps, 8 envs, MLP 2x128: {ppo_rate:.0f} env steps/s, env share {share * 100:.1f} %")
    print(json.dumps({
        "ticks_per_s_batched_force": round(rows[("force", "batch N=64")] * ticks_per_step),
        "ticks_per_s_wall_contact": round(wall_ticks),
        "wall_contact_penetration_mm": round(wall_depth, 4),
        "ticks_per_s_batched_visual": round(rows[("visual", "batch N=64")] * ticks_per_step),
        "env_steps_per_s_batched_force": round(rows[("force", "batch N=64")]),
        "ppo_env_time_fraction": round(share, 4),
        **six,
    }))


if __name__ == "__main__":
    main()
