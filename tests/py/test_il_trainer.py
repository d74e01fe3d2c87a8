"""GuidedPPO: ML-Agents reward-signal combination, per-signal gammas, PPO-only reduction, GAIL+BC smoke run."""

from __future__ import annotations

import contextlib
from typing import Any

import numpy as np
import pytest
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.logger import KVWriter, Logger
from stable_baselines3.common.vec_env import VecNormalize

from hapticsim.envs.vec_env import PipeInsertionVecEnv
from hapticsim.il.config import (
    BehavioralCloningSettings,
    GAILSettings,
    NetworkSettings,
    PPOHyperparameters,
    RewardSignalSettings,
    TrainerSettings,
)
from hapticsim.il.policy import UncheckedDiagGaussianDistribution
from hapticsim.il.rollout import TrainingVecNormalize
from hapticsim.il.trainer import GuidedPPO, MultiHeadActorCriticPolicy, make_guided_ppo

torch.set_num_threads(1)

OBS_DIM, ACT_DIM = 8, 3


def settings(*, gamma_ext: float = 0.99, gamma_gail: float = 0.9, ext_strength: float = 1.0, gail: bool = True,
             bc: bool = True, buffer_size: int = 32, normalize: bool = True,
             beta_schedule: str | None = None, time_horizon: int = 64) -> TrainerSettings:
    signals: dict = {"extrinsic": RewardSignalSettings(gamma=gamma_ext, strength=ext_strength)}
    if gail:
        signals["gail"] = GAILSettings(gamma=gamma_gail, strength=0.5, use_actions=True, demo_path="demo",
                                       network_settings=NetworkSettings(hidden_units=16, num_layers=2))
    return TrainerSettings(
        hyperparameters=PPOHyperparameters(batch_size=16, buffer_size=buffer_size, num_epoch=2,
                                           beta_schedule=beta_schedule),
        network_settings=NetworkSettings(hidden_units=16, num_layers=2, normalize=normalize),
        reward_signals=signals, time_horizon=time_horizon,
        behavioral_cloning=BehavioralCloningSettings(demo_path="demo", steps=10_000) if bc else None)


def demos(n: int = 64, seed: int = 1) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    obs = rng.normal(0.0, 0.1, (n, OBS_DIM)).astype(np.float32)
    obs[:, 7] = np.abs(obs[:, 7])
    return obs, rng.uniform(-1.0, 1.0, (n, ACT_DIM)).astype(np.float32)


def one_rollout(ts: TrainerSettings, max_episode_steps: int = 200, seed: int = 3, **ppo_kwargs: Any) -> GuidedPPO:
    env = PipeInsertionVecEnv(2, condition=1, max_episode_steps=max_episode_steps)
    model = make_guided_ppo(env, ts, *demos(), seed=seed, **ppo_kwargs)
    _, callback = model._setup_learn(model.n_steps * model.n_envs, callback=None)
    assert model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
    return model


def reference_gae(rewards: np.ndarray, values: np.ndarray, episode_starts: np.ndarray, last_values: np.ndarray,
                  last_dones: np.ndarray, gamma: float, lam: float, time_horizon: int | None = None,
                  carried: list[int] | None = None) -> np.ndarray:
    """Independent GAE: per environment, float64, done flags derived from the next step's episode start.
    With ``time_horizon``: ML-Agents' trajectories (``carried`` steps before the rollout), split by a
    forward pass; each trajectory's last step bootstraps with the next value and the sum stops there."""
    t_len, n_envs = rewards.shape
    out = np.zeros((t_len, n_envs))
    for e in range(n_envs):
        ends = set()
        if time_horizon is not None:
            length = carried[e] if carried else 0
            for t in range(t_len):
                length = 1 if episode_starts[t, e] else length + 1
                if length == time_horizon:
                    ends.add(t)
                    length = 0
        next_v = float(last_values[e])
        next_done = float(last_dones[e])
        acc = 0.0
        for t in range(t_len - 1, -1, -1):
            mask = 1.0 - next_done
            if t in ends:
                acc = 0.0
            acc = rewards[t, e] + gamma * next_v * mask - values[t, e] + gamma * lam * mask * acc
            out[t, e] = acc
            next_v, next_done = float(values[t, e]), float(episode_starts[t, e])
    return out


def reference_advantages(model: GuidedPPO, gammas: list[float]) -> list[np.ndarray]:
    buf = model.rollout_buffer
    return [reference_gae(buf.signal_rewards[..., k].astype(np.float64), buf.signal_values[..., k],
                          buf.episode_starts, buf.signal_last_values[:, k], buf.last_dones, g, model.gae_lambda)
            for k, g in enumerate(gammas)]


def test_time_horizon_cuts_trajectories_as_ml_agents() -> None:
    """time_horizon 5 with 7-step episodes and 16-step rollouts: GAE stops at every 5th step of a
    trajectory (bootstrapped with the next value), trajectories restart at episode starts and carry over
    into the next rollout; a horizon longer than any trajectory is the plain rollout GAE, bit for bit."""
    model = one_rollout(settings(time_horizon=5), max_episode_steps=7)
    assert model.time_horizon == 5
    buf = model.rollout_buffer
    assert buf.episode_starts[1:].any()  # episodes end inside the rollout
    for k, g in enumerate([0.99, 0.9]):
        ref = reference_gae(buf.signal_rewards[..., k].astype(np.float64), buf.signal_values[..., k],
                            buf.episode_starts, buf.signal_last_values[:, k], buf.last_dones, g, model.gae_lambda,
                            time_horizon=5)
        np.testing.assert_allclose(buf.signal_advantages[..., k], ref, rtol=1e-4, atol=1e-5)
        plain = reference_gae(buf.signal_rewards[..., k].astype(np.float64), buf.signal_values[..., k],
                              buf.episode_starts, buf.signal_last_values[:, k], buf.last_dones, g, model.gae_lambda)
        assert np.abs(ref - plain).max() > 1e-3
    # the second rollout continues each environment's trajectory count
    carried = [0, 0]
    for e in range(2):
        for t in range(model.n_steps):
            carried[e] = 1 if buf.episode_starts[t, e] else carried[e] + 1
            carried[e] %= 5
    np.testing.assert_array_equal(model._trajectory_steps, carried)
    _, callback = model._setup_learn(model.n_steps * model.n_envs, callback=None, reset_num_timesteps=False)
    assert model.collect_rollouts(model.env, callback, model.rollout_buffer, model.n_steps)
    buf = model.rollout_buffer
    ref = reference_gae(buf.signal_rewards[..., 0].astype(np.float64), buf.signal_values[..., 0], buf.episode_starts,
                        buf.signal_last_values[:, 0], buf.last_dones, 0.99, model.gae_lambda, time_horizon=5,
                        carried=carried)
    np.testing.assert_allclose(buf.signal_advantages[..., 0], ref, rtol=1e-4, atol=1e-5)

    long = one_rollout(settings(time_horizon=1000), max_episode_steps=7)
    plain = one_rollout(settings(), max_episode_steps=7, time_horizon=None)
    np.testing.assert_array_equal(long.rollout_buffer.advantages, plain.rollout_buffer.advantages)
    with pytest.raises(ValueError, match="time_horizon: expected an integer >= 1, got 0"):
        GuidedPPO(MultiHeadActorCriticPolicy, PipeInsertionVecEnv(1), time_horizon=0)


def test_gail_network_settings_reach_the_discriminator() -> None:
    env = PipeInsertionVecEnv(1, condition=1)
    for normalize in (True, False):
        ts = settings()
        gail = ts.reward_signals["gail"]
        gail.network_settings = NetworkSettings(hidden_units=24, num_layers=3, normalize=normalize)
        model = make_guided_ppo(env, ts, *demos(), seed=0)
        assert model.gail is not None
        assert (model.gail.discriminator.normalizer is not None) is normalize
        linears = [m for m in model.gail.discriminator.modules() if isinstance(m, torch.nn.Linear)]
        assert [m.out_features for m in linears] == [24, 24, 24, 1]


def test_gail_rewards_are_mixed_not_substituted() -> None:
    model = one_rollout(settings())
    buf = model.rollout_buffer
    assert model.signal_names == ["extrinsic", "gail"] and model.policy.value_net.out_features == 2
    # the stored per-signal values are the policy's heads on the buffer's observations
    with torch.no_grad():
        heads = model.policy.all_values(torch.as_tensor(buf.observations.reshape(-1, OBS_DIM))).numpy()
    np.testing.assert_allclose(buf.signal_values.reshape(-1, 2), heads, rtol=1e-5, atol=1e-6)
    # replay the rollout's actions in a fresh environment with the same seed: the raw (un-normalised)
    # observations and the extrinsic rewards (env reward x strength 1) are what the buffer holds
    replay = PipeInsertionVecEnv(2, condition=1, max_episode_steps=200)
    replay.seed(3)
    obs = replay.reset()
    for t in range(model.n_steps):
        np.testing.assert_allclose(buf.raw_observations[t], obs, rtol=1e-6)
        obs, rew, _, _ = replay.step(np.clip(buf.actions[t], -1.0, 1.0))
        np.testing.assert_allclose(buf.signal_raw_rewards[t, :, 0], rew, rtol=1e-6)
    assert not np.allclose(buf.raw_observations, buf.observations)  # the policy sees normalised ones
    gail_r = model.gail.reward(buf.raw_observations, buf.actions)
    np.testing.assert_allclose(buf.signal_raw_rewards[..., 1], gail_r, rtol=1e-6)
    assert np.all(gail_r > 0)
    a_ext, a_gail = reference_advantages(model, [0.99, 0.9])
    np.testing.assert_allclose(buf.advantages, a_ext + a_gail, rtol=1e-4, atol=1e-5)
    assert np.abs(a_ext).max() > 1e-3 and np.abs(a_gail).max() > 1e-3
    # not the GAIL part alone, not the extrinsic part alone
    assert np.abs(buf.advantages - a_gail).max() > 1e-3
    assert np.abs(buf.advantages - a_ext).max() > 1e-3

    # zeroing the extrinsic reward (same seed: same observations, actions, GAIL rewards) changes the advantages
    zero = one_rollout(settings(ext_strength=0.0))
    zbuf = zero.rollout_buffer
    np.testing.assert_array_equal(zbuf.observations, buf.observations)
    np.testing.assert_allclose(zbuf.signal_raw_rewards[..., 1], buf.signal_raw_rewards[..., 1])
    np.testing.assert_array_equal(zbuf.signal_raw_rewards[..., 0], 0.0)
    assert np.abs(zbuf.advantages - buf.advantages).max() > 1e-3
    z_ext, z_gail = reference_advantages(zero, [0.99, 0.9])
    np.testing.assert_allclose(zbuf.advantages, z_ext + z_gail, rtol=1e-4, atol=1e-5)
    # the difference is exactly the change of the extrinsic part
    np.testing.assert_allclose(buf.advantages - zbuf.advantages, a_ext - z_ext, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("gammas", [(0.99, 0.5), (0.6, 0.97)])
def test_per_signal_gammas_are_honoured(gammas: tuple[float, float]) -> None:
    # short episodes: truncations inside the rollout exercise the per-signal bootstrap
    model = one_rollout(settings(gamma_ext=gammas[0], gamma_gail=gammas[1], buffer_size=48), max_episode_steps=10)
    buf = model.rollout_buffer
    assert model.gammas == list(gammas)
    assert buf.truncations, "the rollout should contain truncated episodes"
    bootstrap = buf.signal_rewards - buf.signal_raw_rewards
    expected = np.zeros_like(bootstrap)
    for t, i, term in buf.truncations:
        with torch.no_grad():
            v = model.policy.all_values(torch.as_tensor(term[None], dtype=torch.float32)).numpy()[0]
        expected[t, i] = np.asarray(gammas) * v
    np.testing.assert_allclose(bootstrap, expected, rtol=1e-5, atol=1e-6)
    assert np.abs(expected).max() > 0
    refs = reference_advantages(model, list(gammas))
    np.testing.assert_allclose(buf.advantages, refs[0] + refs[1], rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(buf.signal_advantages[..., 0], refs[0], rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(buf.signal_advantages[..., 1], refs[1], rtol=1e-4, atol=1e-5)
    # the gammas swapped give a different result (the test could tell them apart)
    swapped = reference_advantages(model, list(gammas[::-1]))
    assert np.abs(buf.advantages - (swapped[0] + swapped[1])).max() > 1e-3


def test_ppo_only_has_one_value_head_and_matches_sb3_ppo() -> None:
    ts = settings(gail=False, bc=False, normalize=False, beta_schedule="constant")
    model = make_guided_ppo(PipeInsertionVecEnv(2, condition=1, max_episode_steps=20), ts, None, None, seed=5,
                            use_gail=False, use_bc=False)
    assert model.gail is None and model.bc is None and model.signal_names == ["extrinsic"]
    assert isinstance(model.policy, MultiHeadActorCriticPolicy)
    assert model.policy.value_net.out_features == 1
    assert model.n_steps == 16 and model.batch_size == 16 and model.n_epochs == 2
    before = {k: v.clone() for k, v in model.policy.state_dict().items()}
    model.learn(64)
    assert model.num_timesteps == 64
    # plain SB3 PPO with the same hyperparameters (built after, since seeding is global): same parameters
    ref = PPO("MlpPolicy", PipeInsertionVecEnv(2, condition=1, max_episode_steps=20), n_steps=16, batch_size=16,
              n_epochs=2, learning_rate=model.learning_rate, clip_range=model.clip_range, gae_lambda=0.95,
              ent_coef=model.ent_coef, gamma=0.99, vf_coef=0.5, max_grad_norm=np.inf,
              policy_kwargs={k: v for k, v in model.policy_kwargs.items()  # SB3's own Adam, not the fused one
                             if k not in ("n_value_heads", "optimizer_kwargs")}, seed=5,
              device="cpu")
    for k, v in ref.policy.state_dict().items():
        torch.testing.assert_close(before[k], v)
    ref.learn(64)
    changed = False
    for k, v in ref.policy.state_dict().items():
        torch.testing.assert_close(model.policy.state_dict()[k], v, rtol=1e-4, atol=1e-5)
        changed |= not torch.equal(before[k], v)
    assert changed


class _Capture(KVWriter):
    def __init__(self) -> None:
        self.records: list[dict] = []

    def write(self, key_values: dict, key_excluded: dict, step: int = 0) -> None:
        self.records.append(dict(key_values))


def test_short_learn_with_gail_and_bc_logs_and_trains_the_discriminator() -> None:
    env = PipeInsertionVecEnv(2, condition=1, max_episode_steps=50)
    model = make_guided_ppo(env, settings(buffer_size=64), *demos(), seed=0)
    capture = _Capture()
    model.set_logger(Logger(folder=None, output_formats=[capture]))
    assert model.bc is not None and model.gail is not None
    assert model.bc.obs_transform is not None  # demonstrations go through the VecNormalize statistics
    disc_before = [p.detach().clone() for p in model.gail.discriminator.parameters()]
    actor_before = [p.detach().clone() for p in model.bc.parameters]
    model.learn(3 * 64, log_interval=1)
    keys = set().union(*capture.records)
    for key in ("gail/loss", "gail/policy_estimate", "gail/expert_estimate", "gail/gradient_penalty_loss",
                "bc/loss", "bc/learning_rate", "rewards/extrinsic_mean", "rewards/gail_mean",
                "train/value_loss_extrinsic", "train/value_loss_gail"):
        assert key in keys, key
    bc_losses = [r["bc/loss"] for r in capture.records if "bc/loss" in r]
    assert all(np.isfinite(bc_losses)) and bc_losses[0] > 0
    assert model.bc.has_updated
    assert any(not torch.equal(a, b) for a, b in zip(disc_before, model.gail.discriminator.parameters(), strict=True))
    assert any(not torch.equal(a, b) for a, b in zip(actor_before, model.bc.parameters, strict=True))


def test_pretrain_bc_seeds_the_normaliser_and_clones_before_the_first_rollout() -> None:
    """DIL initialisation (guidance.bc_pretrain_updates): the normaliser takes the demonstrations' statistics
    (constant columns keep variance 1) and the BC loss on them falls; refused without BC or after training."""
    env = PipeInsertionVecEnv(2, condition=1, max_episode_steps=50)
    obs, _ = demos(n=96)
    obs[:, 0] = 0.25  # a column constant in the demonstrations
    act = np.clip(obs[:, 1:4] * 8.0, -1.0, 1.0)  # a mapping the policy can clone
    model = make_guided_ppo(env, settings(gail=False), obs, act, seed=0)
    assert model.bc is not None

    def mean_action_error() -> float:
        normalised = model.get_env().normalize_obs(obs)
        return float(np.mean((model.predict(normalised, deterministic=True)[0] - act) ** 2))

    before = mean_action_error()
    stats = model.pretrain_bc(150)
    rms = model.get_env().obs_rms
    np.testing.assert_allclose(rms.mean, obs.astype(np.float64).mean(axis=0))
    assert rms.var[0] == 1.0
    np.testing.assert_allclose(rms.var[1:], obs[:, 1:].astype(np.float64).var(axis=0))
    assert rms.count == 96.0
    assert stats["updates"] == 150.0 and np.isfinite(stats["loss"])
    assert mean_action_error() < 0.25 * before
    assert model.bc.steps == 10_000  # the inline schedule is unchanged
    model.pretrain_bc(0)  # nothing to do
    with pytest.raises(ValueError, match="updates"):
        model.pretrain_bc(-1)
    model.learn(model.n_steps * model.n_envs)
    with pytest.raises(ValueError, match="only before training"):
        model.pretrain_bc(1)
    baseline = make_guided_ppo(PipeInsertionVecEnv(1, condition=1), settings(gail=False, bc=False), None, None, seed=0)
    with pytest.raises(ValueError, match="no behavioural cloning"):
        baseline.pretrain_bc(1)


def test_fast_paths_learn_what_the_straightforward_trainer_learns() -> None:
    """The speed-ups of issue 15 only reorder floating-point work: a short GAIL + BC run with them (fused Adam
    for the policy, the actor alone during collection, the unchecked Gaussian, statistics read back once)
    ends with the parameters, discriminator and logged statistics of the same run on SB3's single-tensor
    Adam, its checked Gaussian and the full forward pass in collection (within float rounding)."""

    def run(reference: bool) -> tuple[GuidedPPO, list[dict]]:
        env: Any = PipeInsertionVecEnv(2, condition=1, max_episode_steps=50)
        extra: dict[str, Any] = {}
        if reference:  # SB3's own VecNormalize (make_guided_ppo keeps a given one)
            env = VecNormalize(env, norm_obs=True, norm_reward=False, clip_obs=5.0)
            extra["policy_kwargs"] = {"net_arch": {"pi": [16, 16], "vf": [16, 16]}, "activation_fn": torch.nn.SiLU,
                                      "optimizer_kwargs": {"eps": 1e-5}}
        model = make_guided_ppo(env, settings(buffer_size=64), *demos(), seed=4, **extra)
        policy = model.policy
        assert isinstance(policy, MultiHeadActorCriticPolicy)
        if reference:
            assert not model._fused_adam and not policy.optimizer.defaults["fused"]
            policy.action_dist = DiagGaussianDistribution(ACT_DIM)
            policy.actions_only = contextlib.nullcontext  # type: ignore[method-assign]
        else:
            assert policy.optimizer.defaults["fused"] and policy.optimizer.defaults["eps"] == 1e-5
            assert isinstance(policy.action_dist, UncheckedDiagGaussianDistribution)
            assert type(model.get_vec_normalize_env()) is TrainingVecNormalize
        capture = _Capture()
        model.set_logger(Logger(folder=None, output_formats=[capture]))
        model.learn(3 * 64, log_interval=1)
        return model, capture.records

    fast, fast_logs = run(False)
    ref, ref_logs = run(True)
    for (name, a), b in zip(fast.policy.state_dict().items(), ref.policy.state_dict().values(), strict=True):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6, msg=name)
    assert fast.gail is not None and ref.gail is not None
    for a, b in zip(fast.gail.discriminator.state_dict().values(), ref.gail.discriminator.state_dict().values(),
                    strict=True):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)
    fast_norm, ref_norm = fast.get_vec_normalize_env(), ref.get_vec_normalize_env()
    assert fast_norm is not None and ref_norm is not None and type(ref_norm) is VecNormalize
    np.testing.assert_array_equal(fast_norm.obs_rms.mean, ref_norm.obs_rms.mean)  # the same observations
    np.testing.assert_array_equal(fast_norm.obs_rms.var, ref_norm.obs_rms.var)
    assert fast_norm.obs_rms.count == ref_norm.obs_rms.count
    assert fast_norm.ret_rms.count == 1e-4 and ref_norm.ret_rms.count > 1  # return statistics: not kept (unused)
    np.testing.assert_allclose(fast.rollout_buffer.signal_returns, ref.rollout_buffer.signal_returns, rtol=1e-5,
                               atol=1e-6)
    assert len(fast_logs) == len(ref_logs) == 3
    for f, r in zip(fast_logs, ref_logs, strict=True):
        assert list(f) == list(r)  # the same statistics, in the same order
        for key, value in r.items():
            if isinstance(value, float) and not key.startswith("time/"):
                np.testing.assert_allclose(f[key], value, rtol=1e-4, atol=1e-6, err_msg=key)


def test_actions_only_forward_samples_what_the_full_forward_samples() -> None:
    """Inside ``actions_only`` the forward pass skips the critic: the same actions and log-probabilities from the
    same random draws, bit for bit, and zero values."""
    model = make_guided_ppo(PipeInsertionVecEnv(2, condition=1), settings(), *demos(), seed=2)
    policy = model.policy
    assert isinstance(policy, MultiHeadActorCriticPolicy)
    obs = torch.as_tensor(demos(n=9)[0])
    with torch.no_grad():
        torch.manual_seed(11)
        actions, values, log_prob = policy(obs)
        torch.manual_seed(11)
        with policy.actions_only():
            assert policy._actor_mlp is not None  # the SiLU MLP actor: its layers called as functions
            fast_actions, fast_values, fast_log_prob = policy(obs)
        assert policy._values_in_forward
        torch.manual_seed(11)
        checked = DiagGaussianDistribution(ACT_DIM).proba_distribution(policy.action_net(
            policy.mlp_extractor.forward_actor(obs)), policy.log_std)
        checked_actions = checked.get_actions()
    assert torch.equal(fast_actions, actions) and torch.equal(fast_log_prob, log_prob)
    assert torch.equal(checked_actions, actions) and torch.equal(checked.log_prob(checked_actions), log_prob)
    assert values.shape == fast_values.shape == (9, 1) and not torch.all(values == 0.0)
    assert torch.all(fast_values == 0.0)


def test_mlp_actor_layers_only_for_plain_mlp_actors() -> None:
    """The by-hand paths (rollout forward, BC gradients) take SB3's plain MLP actor only; anything else keeps
    SB3's own code."""
    from hapticsim.il.policy import mlp_actor_layers

    def policy(**kwargs: Any) -> MultiHeadActorCriticPolicy:
        env = PipeInsertionVecEnv(1, condition=1)
        return GuidedPPO(MultiHeadActorCriticPolicy, env, policy_kwargs=kwargs, n_steps=8, batch_size=8).policy

    layers = mlp_actor_layers(policy(net_arch={"pi": [8, 8], "vf": [4]}, activation_fn=torch.nn.SiLU))
    assert layers is not None and [m.out_features for m in layers[0]] == [8, 8, ACT_DIM]
    assert mlp_actor_layers(policy(net_arch={"pi": [8], "vf": [4]}, activation_fn=torch.nn.ELU)) is None

    class OwnDistribution(MultiHeadActorCriticPolicy):
        def get_distribution(self, obs: Any) -> Any:
            return super().get_distribution(obs)

    custom = GuidedPPO(OwnDistribution, PipeInsertionVecEnv(1, condition=1), n_steps=8, batch_size=8).policy
    assert mlp_actor_layers(custom) is None


@pytest.mark.parametrize("n_heads", [1, 2])
def test_hand_written_ppo_gradients_equal_autograd(n_heads: int) -> None:
    """Issue 15: :func:`ppo_minibatch_gradients` gives the loss and statistics (float tolerance) and the parameter
    gradients (bit for bit) of SB3's PPO loss built through ``evaluate_actions`` and ``backward()``, with ratios
    below, inside and above the clip range, advantages of both signs and one or two value heads."""
    from hapticsim.il.guided_ppo import ppo_minibatch_gradients
    from hapticsim.il.policy import mlp_actor_layers, mlp_critic_layers

    model = make_guided_ppo(PipeInsertionVecEnv(2, condition=1), settings(gail=n_heads == 2), *demos(), seed=7)
    policy = model.policy
    assert isinstance(policy, MultiHeadActorCriticPolicy) and policy.n_value_heads == n_heads
    with torch.no_grad():
        policy.log_std.add_(torch.tensor([0.3, -0.2, 0.1]))
    rng = np.random.default_rng(5)
    n = 48
    obs = torch.as_tensor(rng.normal(0.0, 1.0, (n, OBS_DIM)).astype(np.float32))
    with torch.no_grad():
        actions, _, log_prob = policy(obs)
    old_log_prob = log_prob + torch.as_tensor(rng.normal(0.0, 0.3, n).astype(np.float32))
    adv = torch.as_tensor(rng.normal(0.0, 1.0, n).astype(np.float32))
    returns = torch.as_tensor(rng.normal(0.0, 1.0, (n, n_heads)).astype(np.float32))
    clip_range, ent_coef, vf_coef = 0.2, 0.01, 0.5
    ratio = torch.exp(log_prob - old_log_prob)
    assert bool((ratio < 0.8).any()) and bool((ratio > 1.2).any()) and bool(((ratio > 0.8) & (ratio < 1.2)).any())

    values, lp, entropy = policy.evaluate_actions_all(obs, actions)  # SB3's path, as GuidedPPO.train builds it
    assert entropy is not None
    r = torch.exp(lp - old_log_prob)
    policy_loss = -torch.min(adv * r, adv * torch.clamp(r, 1.0 - clip_range, 1.0 + clip_range)).mean()
    per_signal = ((returns - values) ** 2).mean(dim=0)
    loss = policy_loss + ent_coef * -torch.mean(entropy) + vf_coef * per_signal.sum()
    for p in policy.parameters():
        p.grad = None
    loss.backward()
    reference = {name: p.grad.clone() for name, p in policy.named_parameters() if p.grad is not None}

    actor, critic = mlp_actor_layers(policy), mlp_critic_layers(policy)
    assert actor is not None and critic is not None
    for p in policy.parameters():
        p.grad = None
    hand_loss, row, approx_kl = ppo_minibatch_gradients(actor, critic, policy.log_std, obs, actions, old_log_prob,
                                                        adv, returns, clip_range, ent_coef, vf_coef)
    torch.testing.assert_close(hand_loss, loss.detach(), rtol=1e-6, atol=1e-7)
    expected_row = torch.cat([torch.stack([policy_loss, per_signal.sum()]), per_signal,
                              torch.stack([-torch.mean(entropy), torch.mean((torch.abs(r - 1.0) > clip_range).float()),
                                           torch.mean(r - 1.0 - (lp - old_log_prob))])]).detach()
    torch.testing.assert_close(row, expected_row, rtol=1e-5, atol=1e-7)
    assert float(approx_kl) == float(row[-1])
    hand = {name: p.grad for name, p in policy.named_parameters() if p.grad is not None}
    assert hand.keys() == reference.keys() == {name for name, _ in policy.named_parameters()}
    for name, ref in reference.items():
        assert float(ref.abs().max()) > 0.0, name
        assert torch.equal(hand[name], ref), name  # the same operations in the same order: the same bits


def test_batch_running_mean_std_is_sb3s_bit_for_bit() -> None:
    """TrainingVecNormalize's observation statistics (BatchRunningMeanStd, np.mean's and np.var's ufunc calls
    without their Python layers) equal SB3's RunningMeanStd exactly over many batches of very different scales;
    other inputs (float64, one row) go through SB3's own update."""
    from stable_baselines3.common.running_mean_std import RunningMeanStd

    from hapticsim.il.rollout import BatchRunningMeanStd, TrainingVecNormalize

    rng = np.random.default_rng(3)
    ref, fast = RunningMeanStd(shape=(9,)), BatchRunningMeanStd(shape=(9,))
    for i in range(2000):
        rows = 1 + i % 7
        x = rng.normal(size=(rows, 9)) * rng.uniform(1e-3, 1e3, size=9) + rng.normal(size=9) * 50
        x = x.astype(np.float64 if i % 13 == 0 else np.float32)
        ref.update(x)
        fast.update(x)
    assert np.array_equal(ref.mean, fast.mean) and np.array_equal(ref.var, fast.var) and ref.count == fast.count
    venv = TrainingVecNormalize(PipeInsertionVecEnv(2, condition=1), norm_obs=True, norm_reward=False)
    assert type(venv.obs_rms) is BatchRunningMeanStd and venv.obs_rms.count == RunningMeanStd().count
