"""Export recorded demonstrations as a Minari dataset (optional dependency: ``pip install "hapticsim[minari]"``).

One Minari episode per demonstration: observations (N + 1, D) of the chosen mode (float32, as the
Gymnasium environment returns them), actions (N, 3), rewards (N,), terminations = success on the last
step, truncations = the last step of an unsuccessful demonstration. The dataset's environment spec is
``env_id`` with the demonstrations' EnvConfig as keyword arguments, so
``dataset.recover_environment()`` builds the environment they were recorded in (6-DOF demonstrations:
``hapticsim/PipeInsertion6D-v0`` when `env_id` is left at the 3-DOF default, actions (N, 6), the environment's
own scalar-distance layout only). Nothing is downloaded:
the dataset is written under ``data_path`` (or ``$MINARI_DATASETS_PATH``, else ``~/.minari/datasets``).
"""

from __future__ import annotations

import os
import warnings
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from hapticsim.demos.codec import TASK_6D
from hapticsim.demos.dataset import Demonstration, _as_demonstrations

DEFAULT_ENV_ID = "hapticsim/PipeInsertion-v0"
DEFAULT_ENV_ID_6D = "hapticsim/PipeInsertion6D-v0"


def _import_minari() -> Any:
    try:
        import minari
        from minari.data_collector import EpisodeBuffer
    except ImportError as err:  # pragma: no cover - exercised only without minari
        raise ImportError("exporting to Minari needs the minari package: pip install \"hapticsim[minari]\" "
                          "(or pip install \"minari[hdf5]>=0.5\")") from err
    return minari, EpisodeBuffer


def export_minari(demos: Iterable[Demonstration] | str | os.PathLike[str], dataset_id: str,
                  env_id: str = DEFAULT_ENV_ID, obs_mode: str = "force", distance_obs: str = "scalar",
                  data_path: str | os.PathLike[str] | None = None, description: str | None = None) -> Any:
    """Write `demos` (Demonstrations, files or a directory) as the Minari dataset `dataset_id` and
    return the MinariDataset. All demonstrations must share one observation layout (ValueError)."""
    minari, EpisodeBuffer = _import_minari()
    import gymnasium as gym

    import hapticsim.envs  # noqa: F401  (registers the environment)

    demonstrations = _as_demonstrations(demos)
    if not demonstrations:
        raise ValueError("export_minari: no demonstrations given")
    config = {**demonstrations[0].env_config, "obs_mode": obs_mode, "distance_obs": distance_obs,
              "task": demonstrations[0].task}
    for demo in demonstrations:
        demo.check_compatible(config)
    kwargs = {k: v for k, v in config.items() if k != "task"}
    if demonstrations[0].task == TASK_6D:
        if distance_obs != "scalar":
            raise ValueError(f"distance_obs: the 6-DOF environment observes the scalar distance only, not "
                             f"{distance_obs!r} (a Minari dataset must match its environment)")
        kwargs.pop("distance_obs")
        env_id = DEFAULT_ENV_ID_6D if env_id == DEFAULT_ENV_ID else env_id
    env = gym.make(env_id, **kwargs)
    buffers = []
    for i, demo in enumerate(demonstrations):
        obs = demo.observations(obs_mode, include_final=True, distance_obs=distance_obs).astype(np.float32)
        n = demo.length
        terminations = np.zeros(n, dtype=bool)
        truncations = np.zeros(n, dtype=bool)
        if demo.success:
            terminations[-1] = True
        else:
            truncations[-1] = True
        seed = demo.meta.get("seed")
        buffers.append(EpisodeBuffer(
            id=i, seed=int(seed) if isinstance(seed, int) and not isinstance(seed, bool) else None,
            observations=obs, actions=demo.actions().astype(np.float32),
            rewards=np.asarray(demo.arrays["reward"], dtype=np.float64), terminations=terminations,
            truncations=truncations))
    previous = os.environ.get("MINARI_DATASETS_PATH")
    if data_path is not None:
        Path(data_path).mkdir(parents=True, exist_ok=True)
        os.environ["MINARI_DATASETS_PATH"] = str(Path(data_path).resolve())
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message=r".*(code_permalink|author|author_email|eval_env).*",
                                    category=UserWarning)
            dataset = minari.create_dataset_from_buffers(
                dataset_id=dataset_id, buffer=buffers, env=env, eval_env=env.spec,
                algorithm_name="hapticsim DCI simulated operator", author="hapticsim",
                description=description or (f"{len(buffers)} hapticsim demonstrations, obs_mode={obs_mode}, "
                                            f"distance_obs={distance_obs}, condition={config.get('condition')}"),
                requirements=["hapticsim"])
    finally:
        env.close()
        if data_path is not None:
            if previous is None:
                os.environ.pop("MINARI_DATASETS_PATH", None)
            else:
                os.environ["MINARI_DATASETS_PATH"] = previous
    return dataset
