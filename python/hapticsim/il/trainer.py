"""PPO with GAIL and behavioural cloning, Unity ML-Agents semantics, on stable-baselines3 2.9.

:class:`GuidedPPO` extends :class:`stable_baselines3.PPO` at its hooks (no fork):

* **reward signals** (ML-Agents ``reward_signals``): ``extrinsic`` (environment reward x ``strength``, the
  algorithm's ``gamma``) and optionally ``gail`` (:class:`~hapticsim.il.gail.GAILRewardSignal`, its reward
  already includes its ``strength``, its own ``gamma``). As in ML-Agents' ``TorchPPOOptimizer`` each signal
  has its **own value head** (:class:`MultiHeadActorCriticPolicy`, one ``value_net`` column per signal), its
  own discounted returns and GAE(lambda) advantages with its own gamma; the PPO advantage is the **sum** of
  the per-signal advantages and the value loss the **sum** of the per-signal value losses. This is exact for
  unequal gammas (no single-head approximation).
* :meth:`GuidedPPO.collect_rollouts` calls SB3's collection through a recording proxy of the environment
  (raw rewards, truncations with their terminal observations, and, below a ``VecNormalize``, the raw
  observations), then recomputes: per-signal rewards, per-signal values of the buffer's observations with
  the current policy (the policy does not change during collection, so these are the values collection
  saw), the bootstrap values of the last observations, and per-signal GAE with SB3's episode-start
  handling. Truncated episodes (``TimeLimit.truncated``) are bootstrapped as SB3 does, per signal:
  ``r_k += gamma_k * V_k(terminal_obs)``. ML-Agents' ``time_horizon``: each environment's experience is
  cut into trajectories of at most ``time_horizon`` steps (counted from the episode's start, across
  rollouts, as ML-Agents' ``AgentProcessor`` does) and GAE does not look past a trajectory's end, which is
  bootstrapped with the value of the next observation (:func:`trajectory_cuts`, ``gae(cuts=...)``).
* :meth:`GuidedPPO.train` is its own loop over ``rollout_buffer.get(batch_size)``: clipped surrogate on the
  summed advantages normalised per minibatch, entropy bonus (ML-Agents ``beta``, decayed as ML-Agents'
  ``beta_schedule``), value loss summed over the signals (clipping optional via ``clip_range_vf``), and
  after each minibatch's optimiser step ONE discriminator step
  (:meth:`~hapticsim.il.gail.GAILRewardSignal.update_from_policy_batch`, equal-size expert batch). After
  the PPO epochs of each update :meth:`hapticsim.il.bc.BehavioralCloning.update` runs (when configured).
* Without GAIL the policy has one value head, the extrinsic reward is the environment reward x strength,
  and the update is SB3's PPO update (with ``max_grad_norm`` as given).

Input normalisation (ML-Agents ``network_settings.normalize``): :func:`make_guided_ppo` wraps the
environment in SB3's ``VecNormalize(norm_obs=True, norm_reward=False, clip_obs=5)`` (ML-Agents' normaliser
clamps to +-5); BC gets ``VecNormalize.normalize_obs`` as ``obs_transform`` (demonstrations are raw), and
the GAIL discriminator sees *raw* observations (taken from ``VecNormalize.get_original_obs`` during
collection) since it has its own normaliser, as in ML-Agents.

Differences from ML-Agents: a rollout's end (``n_steps`` per environment) also ends every trajectory,
bootstrapped, as in SB3; ML-Agents carries a trajectory over into the next buffer. The count carries over
here too, so the other cuts fall where ML-Agents' do. GAIL's ``ignore_done`` is not supported (False,
ML-Agents' current default); gradients are not clipped unless ``max_grad_norm`` is given (ML-Agents does
not clip); learning rate, epsilon and beta decay linearly over the ``learn`` call's ``total_timesteps``
(SB3 progress; pass ``max_steps`` to match ML-Agents) to 0, 0.1 and 1e-5 (ML-Agents' ``DecayedValue``
floors).

Modules: :mod:`hapticsim.il.policy` (the policy with per-signal value heads), :mod:`hapticsim.il.rollout`
(the buffer, GAE and trajectory cuts), :mod:`hapticsim.il.guided_ppo` (the algorithm),
:mod:`hapticsim.il.factory` (:func:`make_guided_ppo`); their public names are re-exported here.
"""

from __future__ import annotations

from hapticsim.il.factory import make_guided_ppo
from hapticsim.il.guided_ppo import GuidedPPO, LinearDecay
from hapticsim.il.policy import MultiHeadActorCriticPolicy
from hapticsim.il.rollout import (
    MultiSignalRolloutBuffer,
    MultiSignalRolloutBufferSamples,
    RolloutRecorder,
    check_time_horizon,
    gae,
    trajectory_cuts,
)

__all__ = [
    "GuidedPPO",
    "LinearDecay",
    "MultiHeadActorCriticPolicy",
    "MultiSignalRolloutBuffer",
    "MultiSignalRolloutBufferSamples",
    "RolloutRecorder",
    "check_time_horizon",
    "gae",
    "make_guided_ppo",
    "trajectory_cuts",
]
