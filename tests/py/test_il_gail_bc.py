"""GAIL reward signal and behavioural cloning (hapticsim.il.gail, hapticsim.il.bc), CPU, seeded.

The modules are loaded by file path so that these tests need neither the compiled extension nor the
rest of the package (``hapticsim/__init__.py`` imports ``_core``).
"""

from __future__ import annotations

import importlib.util
import io
import math
import sys
from pathlib import Path
from types import ModuleType

import gymnasium as gym
import numpy as np
import pytest
import torch
from gymnasium import spaces

torch.set_num_threads(1)

_IL = Path(__file__).resolve().parents[2] / "python" / "hapticsim" / "il"


def _load(name: str) -> ModuleType:
    module_name = f"_hapticsim_il_{name}_under_test"
    if module_name in sys.modules:
        return sys.modules[module_name]
    spec = importlib.util.spec_from_file_location(module_name, _IL / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    spec.loader.exec_module(module)
    return module


gail = _load("gail")
bc = _load("bc")

EPS = 1e-7


def auc(pos: np.ndarray, neg: np.ndarray) -> float:
    """Area under the ROC curve of scores ``pos`` (positives) vs ``neg``: the Mann-Whitney rank statistic."""
    scores = np.concatenate([pos, neg])
    order = np.argsort(scores, kind="mergesort")
    ranks = np.empty(len(scores))
    ranks[order] = np.arange(1, len(scores) + 1)
    # average ranks over ties
    for value in np.unique(scores):
        tie = scores == value
        if tie.sum() > 1:
            ranks[tie] = ranks[tie].mean()
    n_pos, n_neg = len(pos), len(neg)
    return float((ranks[:n_pos].sum() - n_pos * (n_pos + 1) / 2) / (n_pos * n_neg))


def test_auc_helper() -> None:
    assert auc(np.array([2.0, 3.0]), np.array([0.0, 1.0])) == 1.0
    assert auc(np.array([0.0, 1.0]), np.array([2.0, 3.0])) == 0.0
    assert auc(np.array([1.0, 1.0]), np.array([1.0, 1.0])) == 0.5


# ----------------------------------------------------------------------------------------------- GAIL

OBS_DIM = 8


class _Synthetic:
    """Expert observations from N(0.5, Sigma), policy observations uniform in [-1, 1]^8."""

    def __init__(self, seed: int = 0) -> None:
        self.rng = np.random.default_rng(seed)
        a = self.rng.normal(size=(OBS_DIM, OBS_DIM)) * 0.1
        self.mu = np.full(OBS_DIM, 0.5)
        self.cov = a @ a.T / OBS_DIM + 0.15**2 * np.eye(OBS_DIM)

    def expert(self, n: int) -> np.ndarray:
        return self.rng.multivariate_normal(self.mu, self.cov, size=n).astype(np.float32)

    def policy(self, n: int) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, size=(n, OBS_DIM)).astype(np.float32)


def _trained_signal(steps: int = 300, **kwargs: object) -> tuple[object, _Synthetic]:
    data = _Synthetic(0)
    signal = gail.GAILRewardSignal(OBS_DIM, 2, data.expert(2000), seed=0, **kwargs)
    for _ in range(steps):
        signal.update_from_policy_batch(data.policy(64))
    return signal, data


def test_discriminator_separates_expert_from_random_samples() -> None:
    signal, data = _trained_signal(300)
    held_expert, held_policy = data.expert(1000), data.policy(1000)
    d_expert, d_policy = signal.estimate(held_expert), signal.estimate(held_policy)
    assert np.all((d_expert > 0) & (d_expert < 1)) and np.all((d_policy > 0) & (d_policy < 1))
    score = auc(d_expert, d_policy)
    print(f"GAIL held-out AUC after 300 steps: {score:.4f}")
    assert score > 0.9
    r_expert, r_policy = signal.reward(held_expert), signal.reward(held_policy)
    assert r_expert.dtype == np.float32 and r_expert.shape == (1000,)
    assert r_expert.mean() > r_policy.mean() + 0.3
    assert np.all(r_expert >= 0) and np.all(r_policy >= 0)


def test_untrained_discriminator_does_not_separate() -> None:
    signal, data = _trained_signal(0)
    assert abs(auc(signal.estimate(data.expert(1000)), signal.estimate(data.policy(1000))) - 0.5) < 0.35
    # and the update moves the estimates the right way
    stats = [signal.update_from_policy_batch(data.policy(64)) for _ in range(60)]
    assert stats[-1]["expert_estimate"] > stats[-1]["policy_estimate"]
    assert set(stats[0]) == {"loss", "discriminator_loss", "policy_estimate", "expert_estimate",
                             "gradient_penalty", "gradient_penalty_loss"}
    for s in stats:
        assert math.isclose(s["loss"], s["discriminator_loss"] + 10.0 * s["gradient_penalty"], rel_tol=1e-5)


def test_use_actions_changes_input_width_and_dependence() -> None:
    rng = np.random.default_rng(1)
    obs, act = rng.normal(size=(50, OBS_DIM)).astype(np.float32), rng.uniform(-1, 1, (50, 3)).astype(np.float32)
    plain = gail.GAILRewardSignal(OBS_DIM, 3, obs, act, use_actions=False, hidden_units=16)
    with_actions = gail.GAILRewardSignal(OBS_DIM, 3, obs, act, use_actions=True, hidden_units=16)
    with_dones = gail.GAILRewardSignal(OBS_DIM, 3, obs, act, use_actions=True, use_dones=True,
                                       expert_dones=np.zeros(50), hidden_units=16)
    assert plain.discriminator.input_width == OBS_DIM
    assert with_actions.discriminator.input_width == OBS_DIM + 3
    assert with_dones.discriminator.input_width == OBS_DIM + 3 + 1
    other = rng.uniform(-1, 1, (50, 3)).astype(np.float32)
    np.testing.assert_array_equal(plain.reward(obs, act), plain.reward(obs, other))  # actions ignored
    np.testing.assert_array_equal(plain.reward(obs), plain.reward(obs, act))
    assert not np.allclose(with_actions.reward(obs, act), with_actions.reward(obs, other))
    with pytest.raises(ValueError):
        with_actions.reward(obs)  # actions required
    with pytest.raises(ValueError):
        with_dones.reward(obs, act)  # dones required
    assert with_dones.reward(obs, act, np.ones(50)).shape == (50,)
    with pytest.raises(ValueError):
        gail.GAILRewardSignal(OBS_DIM, 3, obs, None, use_actions=True)


@pytest.mark.parametrize(("gp_on_actions", "min_auc"), [(False, 0.6), (True, 0.8)])
def test_use_actions_discriminator_learns_from_actions(gp_on_actions: bool, min_auc: float) -> None:
    """Same observation distribution for both; expert actions near 0.5, policy actions uniform.

    ML-Agents' penalty (gradient w.r.t. the observation only) pulls the observation gradient to norm 1
    even though the observation carries no information, which slows learning from the action
    (measured AUC 0.66 after 400 steps, 0.86 with ``gradient_penalty_on_actions``; 0.87 without penalty).
    """
    rng = np.random.default_rng(2)
    expert_obs = rng.uniform(-1, 1, (2000, OBS_DIM)).astype(np.float32)
    expert_act = (0.5 + 0.1 * rng.normal(size=(2000, 2))).astype(np.float32)
    signal = gail.GAILRewardSignal(OBS_DIM, 2, expert_obs, expert_act, use_actions=True, seed=3,
                                   gradient_penalty_on_actions=gp_on_actions)
    obs = rng.uniform(-1, 1, (1000, OBS_DIM)).astype(np.float32)
    expert_like = (0.5 + 0.1 * rng.normal(size=(1000, 2))).astype(np.float32)
    random_actions = rng.uniform(-1, 1, (1000, 2)).astype(np.float32)
    for _ in range(400):
        signal.update_from_policy_batch(rng.uniform(-1, 1, (64, OBS_DIM)).astype(np.float32),
                                        rng.uniform(-1, 1, (64, 2)).astype(np.float32))
    score = auc(signal.estimate(obs, expert_like), signal.estimate(obs, random_actions))
    print(f"GAIL use_actions AUC (gradient_penalty_on_actions={gp_on_actions}): {score:.3f}")
    assert score > min_auc
    assert signal.reward(obs, expert_like).mean() > signal.reward(obs, random_actions).mean()


def test_gail_reward_pure_function_hand_numbers() -> None:
    np.testing.assert_allclose(gail.gail_reward(0.0), 0.0, atol=0)
    np.testing.assert_allclose(gail.gail_reward(0.5), -math.log(1 - 0.5 * (1 - EPS)), rtol=1e-6)
    np.testing.assert_allclose(gail.gail_reward(0.5), math.log(2.0), rtol=1e-6)
    np.testing.assert_allclose(gail.gail_reward(0.9, strength=2.0), 2 * math.log(10.0), rtol=1e-5)
    np.testing.assert_allclose(gail.gail_reward(1.0), -math.log(EPS), rtol=1e-6)  # 16.118, finite at D = 1
    np.testing.assert_allclose(gail.gail_reward(0.75, 0.5, epsilon=0.1), -0.5 * math.log(1 - 0.75 * 0.9), rtol=1e-6)
    r = gail.gail_reward(np.array([[0.1, 0.2], [0.3, 0.4]]))
    assert r.dtype == np.float32 and r.shape == (2, 2) and np.all(np.diff(r.ravel()) > 0)


def test_reward_on_hand_set_discriminator_output() -> None:
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(20, OBS_DIM)).astype(np.float32)
    signal = gail.GAILRewardSignal(OBS_DIM, 2, obs, strength=0.3)
    with torch.no_grad():  # zero estimator weights: D = sigmoid(bias) = 0.75 for every input
        signal.discriminator.estimator.weight.zero_()
        signal.discriminator.estimator.bias.fill_(math.log(0.75 / 0.25))
    np.testing.assert_allclose(signal.estimate(obs), 0.75, rtol=1e-6)
    expected = -0.3 * math.log(1 - 0.75 * (1 - EPS))
    np.testing.assert_allclose(signal.reward(obs), expected, rtol=1e-6)
    # SB3 rollout-buffer layout (n_steps, n_envs, obs_dim) -> (n_steps, n_envs)
    assert signal.reward(obs.reshape(5, 4, OBS_DIM)).shape == (5, 4)


def test_discriminator_loss_hand_numbers() -> None:
    e, p = torch.tensor([0.9, 0.6]), torch.tensor([0.1, 0.3])
    expected = -np.mean([math.log(0.9 + EPS) + math.log(0.9 + EPS), math.log(0.6 + EPS) + math.log(0.7 + EPS)])
    assert math.isclose(float(gail.discriminator_loss(e, p)), expected, rel_tol=1e-6)


def test_gradient_penalty_pure_function() -> None:
    unit = torch.tensor([[1.0, 0.0, 0.0], [0.6, 0.8, 0.0], [0.0, 0.0, -1.0]])
    assert float(gail.gradient_penalty(unit)) < 1e-12  # unit gradient norm: no penalty
    zero = torch.zeros(4, 3)  # a constant discriminator: the two-sided penalty is (sqrt(eps) - 1)^2 ~ 1
    assert math.isclose(float(gail.gradient_penalty(zero)), (math.sqrt(EPS) - 1) ** 2, rel_tol=1e-6)
    g = torch.tensor([[3.0, 4.0], [0.0, 0.5]])  # norms 5 and 0.5
    expected = ((math.sqrt(25 + EPS) - 1) ** 2 + (math.sqrt(0.25 + EPS) - 1) ** 2) / 2
    assert math.isclose(float(gail.gradient_penalty(g)), expected, rel_tol=1e-6)
    assert float(gail.gradient_penalty(torch.randn(100, 7, generator=torch.Generator().manual_seed(0)))) >= 0


def test_gradient_penalty_on_network() -> None:
    rng = np.random.default_rng(0)
    data = _Synthetic(1)
    signal = gail.GAILRewardSignal(OBS_DIM, 2, data.expert(200), normalize=False, seed=4)
    p, e = torch.as_tensor(data.policy(64)), torch.as_tensor(data.expert(64))
    gp = signal.compute_gradient_penalty(p, e).item()
    assert gp >= 0 and np.isfinite(gp)
    with torch.no_grad():  # constant network -> zero input gradient -> (sqrt(eps) - 1)^2
        signal.discriminator.estimator.weight.zero_()
    assert math.isclose(signal.compute_gradient_penalty(p, e).item(), (math.sqrt(EPS) - 1) ** 2, rel_tol=1e-5)
    # a network whose estimate is linear-ish in the input: compare with the autograd norm by hand
    signal2 = gail.GAILRewardSignal(OBS_DIM, 2, data.expert(200), normalize=False, seed=5)
    x = torch.as_tensor(rng.uniform(-1, 1, (16, OBS_DIM)).astype(np.float32))
    gp_same = signal2.compute_gradient_penalty(x, x).item()  # interpolating x with itself is x
    xr = x.clone().requires_grad_(True)
    (grad,) = torch.autograd.grad(signal2.discriminator(xr).sum(), xr)
    assert math.isclose(gp_same, float(gail.gradient_penalty(grad)), rel_tol=1e-5)


def test_gradient_penalty_weight_zero_disables_it() -> None:
    data = _Synthetic(2)
    signal = gail.GAILRewardSignal(OBS_DIM, 2, data.expert(500), seed=0, gradient_penalty_weight=10.0)
    no_gp = gail.GAILRewardSignal(OBS_DIM, 2, data.expert(500), seed=0, gradient_penalty_weight=0.0)
    p = data.policy(64)
    first = signal.update_from_policy_batch(p)
    assert first["gradient_penalty"] > 0
    assert no_gp.update_from_policy_batch(p)["gradient_penalty"] == 0.0


def test_normalizer_matches_ml_agents_formula() -> None:
    x = torch.tensor([[1.0, 2.0], [3.0, 6.0], [5.0, 1.0]])
    norm = gail.RunningNormalizer(2)
    norm.update(x)
    # ML-Agents: steps 1 -> 4, mean 0 + sum(x) / 4, var_sum 1 + sum((x - new_mean) * (x - 0))
    mean = x.sum(0) / 4
    var_sum = 1 + ((x - mean) * x).sum(0)
    torch.testing.assert_close(norm.mean.float(), mean)
    torch.testing.assert_close(norm.var_sum.float(), var_sum)
    assert float(norm.steps) == 4
    y = torch.tensor([[2.0, 3.0], [100.0, -100.0]])
    expected = torch.clamp((y - mean) / torch.sqrt(var_sum / 4), -5, 5)
    torch.testing.assert_close(norm(y), expected)
    assert float(norm(y)[1, 0]) == 5.0 and float(norm(y)[1, 1]) == -5.0


@pytest.mark.parametrize("source", ["policy", "expert", "both", "manual"])
def test_normalizer_sources(source: str) -> None:
    data = _Synthetic(3)
    expert = data.expert(500)
    signal = gail.GAILRewardSignal(OBS_DIM, 2, expert, normalize_from=source, seed=0)
    policy = data.policy(64)
    signal.update(policy, None, expert[:64], None)
    steps = float(signal.discriminator.normalizer.steps)
    assert steps == {"policy": 65, "expert": 65, "both": 129, "manual": 1}[source]
    mean = signal.discriminator.normalizer.mean.numpy()
    if source == "policy":
        np.testing.assert_allclose(mean, policy.sum(0) / 65, rtol=1e-5)
    if source == "expert":
        np.testing.assert_allclose(mean, expert[:64].sum(0) / 65, rtol=1e-5)
    signal.update_normalizer(policy)
    assert float(signal.discriminator.normalizer.steps) == steps + 64
    off = gail.GAILRewardSignal(OBS_DIM, 2, expert, normalize=False)
    assert off.discriminator.normalizer is None
    with pytest.raises(ValueError):
        gail.GAILRewardSignal(OBS_DIM, 2, expert, normalize_from="nonsense")


def test_sample_expert_and_batch_checks() -> None:
    data = _Synthetic(4)
    expert = data.expert(30)
    actions = np.arange(60, dtype=np.float32).reshape(30, 2)
    signal = gail.GAILRewardSignal(OBS_DIM, 2, expert, actions, use_actions=True)
    batch = signal.sample_expert(np.random.default_rng(0), 100)  # with replacement, more than stored
    assert batch.obs.shape == (100, OBS_DIM) and batch.actions.shape == (100, 2) and batch.dones.shape == (100,)
    rows = (batch.actions[:, 0] / 2).astype(int)
    np.testing.assert_array_equal(batch.obs, expert[rows])  # obs and actions stay paired
    again = signal.sample_expert(np.random.default_rng(0), 100)
    np.testing.assert_array_equal(batch.obs, again.obs)
    with pytest.raises(ValueError):  # unequal batch sizes
        signal.update(data.policy(10), np.zeros((10, 2)), batch.obs, batch.actions)
    with pytest.raises(ValueError):  # wrong obs width
        signal.reward(np.zeros((3, OBS_DIM + 1)), np.zeros((3, 2)))


def test_state_dict_round_trip_gives_identical_rewards_and_continuation() -> None:
    data = _Synthetic(5)
    expert_obs, expert_act = data.expert(300), data.rng.uniform(-1, 1, (300, 2)).astype(np.float32)

    def make(seed: int) -> object:
        return gail.GAILRewardSignal(OBS_DIM, 2, expert_obs, expert_act, use_actions=True, hidden_units=32, seed=seed)

    signal = make(0)
    batches = [(data.policy(32), data.rng.uniform(-1, 1, (32, 2)).astype(np.float32)) for _ in range(30)]
    for obs, act in batches[:20]:
        signal.update_from_policy_batch(obs, act)
    buf = io.BytesIO()
    torch.save(signal.state_dict(), buf)
    buf.seek(0)
    restored = make(123)
    probe_obs, probe_act = data.policy(200), data.rng.uniform(-1, 1, (200, 2)).astype(np.float32)
    assert not np.array_equal(restored.reward(probe_obs, probe_act), signal.reward(probe_obs, probe_act))
    restored.load_state_dict(torch.load(buf, weights_only=False))
    np.testing.assert_array_equal(restored.reward(probe_obs, probe_act), signal.reward(probe_obs, probe_act))
    # resuming continues exactly as the uninterrupted run (optimizer, normaliser and RNG states)
    for obs, act in batches[20:]:
        a = signal.update_from_policy_batch(obs, act)
        b = restored.update_from_policy_batch(obs, act)
        assert a == b
    np.testing.assert_array_equal(restored.reward(probe_obs, probe_act), signal.reward(probe_obs, probe_act))
    with pytest.raises(ValueError):
        gail.GAILRewardSignal(OBS_DIM, 2, expert_obs).load_state_dict(signal.state_dict())


def test_seeded_construction_is_deterministic() -> None:
    data = _Synthetic(6)
    expert = data.expert(100)
    a = gail.GAILRewardSignal(OBS_DIM, 2, expert, seed=7)
    b = gail.GAILRewardSignal(OBS_DIM, 2, expert, seed=7)
    c = gail.GAILRewardSignal(OBS_DIM, 2, expert, seed=8)
    obs = data.policy(10)
    np.testing.assert_array_equal(a.reward(obs), b.reward(obs))
    assert not np.array_equal(a.reward(obs), c.reward(obs))


class _ReferenceSwish(torch.nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x * torch.sigmoid(x)


class _ReferenceGAIL:
    """The straightforward discriminator step (the implementation before issue 15's speed-up, kept as the
    reference): numpy expert sampling, separate policy, expert and interpolation passes, ``x * sigmoid(x)``,
    single-tensor Adam, one ``item()`` per statistic. Starts from a copy of ``signal``'s network and
    generator states."""

    def __init__(self, signal: object) -> None:
        import copy

        self.s = signal
        self.disc = copy.deepcopy(signal.discriminator)
        for i, module in enumerate(self.disc.encoder):
            if isinstance(module, gail.Swish):
                self.disc.encoder[i] = _ReferenceSwish()
        self.optimizer = torch.optim.Adam(self.disc.parameters(), lr=signal.learning_rate, foreach=False)
        self.gen = torch.Generator().manual_seed(0)
        self.gen.set_state(signal._torch_gen.get_state())
        self.rng = np.random.default_rng(0)
        self.rng.bit_generator.state = signal._np_rng.bit_generator.state

    def extra(self, actions: np.ndarray, dones: np.ndarray) -> torch.Tensor | None:
        if not self.s.use_actions:
            return None
        parts = [torch.as_tensor(actions, dtype=torch.float32)]
        if self.s.use_dones:
            parts.append(torch.as_tensor(dones, dtype=torch.float32).unsqueeze(1))
        return torch.cat(parts, dim=1)

    def update(self, policy_obs: np.ndarray, policy_actions: np.ndarray | None,
               policy_dones: np.ndarray | None = None) -> dict[str, float]:
        s, n = self.s, policy_obs.shape[0]
        idx = self.rng.integers(0, s.expert_obs.shape[0], size=n)
        p_obs = torch.as_tensor(policy_obs, dtype=torch.float32)
        e_obs = torch.as_tensor(s.expert_obs[idx])
        p_extra = self.extra(policy_actions, policy_dones)
        e_extra = self.extra(s.expert_actions[idx], s.expert_dones[idx])
        norm = self.disc.normalizer
        if norm is not None:
            if s.normalize_from in ("expert", "both"):
                norm.update(e_obs)
            if s.normalize_from in ("policy", "both"):
                norm.update(p_obs)
        self.disc.train()
        policy_estimate = self.disc(p_obs, p_extra)
        expert_estimate = self.disc(e_obs, e_extra)
        d_loss = gail.discriminator_loss(expert_estimate, policy_estimate, s.epsilon)
        u = torch.rand(p_obs.shape, generator=self.gen)
        interp_obs = (u * p_obs + (1.0 - u) * e_obs).detach().requires_grad_(True)
        inputs, interp_extra = [interp_obs], None
        if s.use_actions:
            v = torch.rand(p_extra.shape, generator=self.gen)
            interp_extra = (v * p_extra + (1.0 - v) * e_extra).detach().requires_grad_(True)
            if s.gradient_penalty_on_actions:
                inputs.append(interp_extra)
        grads = torch.autograd.grad(self.disc(interp_obs, interp_extra).sum(), inputs, create_graph=True)
        gp = gail.gradient_penalty(torch.cat(grads, dim=1), s.epsilon)
        total = d_loss + s.gradient_penalty_weight * gp
        self.optimizer.zero_grad(set_to_none=True)
        total.backward()
        self.optimizer.step()
        return {"loss": float(total.item()), "discriminator_loss": float(d_loss.item()),
                "policy_estimate": float(policy_estimate.mean().item()),
                "expert_estimate": float(expert_estimate.mean().item()), "gradient_penalty": float(gp.item())}


@pytest.mark.parametrize("settings", [dict(use_actions=True), dict(use_actions=False, normalize_from="both"),
                                      dict(use_actions=True, use_dones=True, gradient_penalty_on_actions=True,
                                           normalize_from="expert")])
def test_gail_update_equals_the_reference_implementation(settings: dict) -> None:
    """Issue 15: the fast discriminator step (expert tensors once, one pass for policy + expert, fused SiLU,
    fused Adam, one read-back) is the straightforward one up to float rounding: same expert draws, same
    interpolation noise, statistics within 1e-5 and parameters and rewards within 1e-6 after 25 steps."""
    data = _Synthetic(9)
    expert_obs = data.expert(224)
    expert_act = data.rng.uniform(-1, 1, (224, 2)).astype(np.float32)
    expert_dones = (data.rng.uniform(size=224) < 0.1).astype(np.float32)
    dones_kw = {"expert_dones": expert_dones} if settings.get("use_dones") else {}
    signal = gail.GAILRewardSignal(OBS_DIM, 2, expert_obs, expert_act, hidden_units=64, seed=4, **settings,
                                   **dones_kw)
    reference = _ReferenceGAIL(signal)
    for _ in range(25):
        obs, act = data.policy(48), data.rng.uniform(-1, 1, (48, 2)).astype(np.float32)
        dones = (data.rng.uniform(size=48) < 0.1).astype(np.float32) if settings.get("use_dones") else None
        fast = signal.update_from_policy_batch(obs, act, dones)
        ref = reference.update(obs, act, dones)
        for key, value in ref.items():
            assert math.isclose(fast[key], value, rel_tol=1e-5, abs_tol=1e-6), key
    moved = 0.0
    for (name, p_fast), p_ref in zip(signal.discriminator.named_parameters(), reference.disc.parameters(),
                                     strict=True):
        torch.testing.assert_close(p_fast, p_ref, rtol=0, atol=1e-6, msg=lambda m, n=name: f"{n}: {m}")
    for p_ref, p_init in zip(reference.disc.parameters(), _ReferenceGAIL(gail.GAILRewardSignal(
            OBS_DIM, 2, expert_obs, expert_act, hidden_units=64, seed=4, **settings, **dones_kw)).disc.parameters(),
            strict=True):
        moved = max(moved, float((p_ref - p_init).detach().abs().max()))
    assert moved > 1e-3  # the steps did change the network
    for name, buffer in reference.disc.named_buffers():  # the normaliser's statistics
        torch.testing.assert_close(dict(signal.discriminator.named_buffers())[name], buffer, rtol=1e-12, atol=0)
    probe = data.policy(500)
    probe_act = data.rng.uniform(-1, 1, (500, 2)).astype(np.float32)
    probe_dones = np.zeros(500, np.float32) if settings.get("use_dones") else None
    with torch.no_grad():
        ref_d = reference.disc(torch.as_tensor(probe), reference.extra(probe_act, probe_dones)).numpy()
    np.testing.assert_allclose(signal.reward(probe, probe_act, probe_dones), gail.gail_reward(ref_d), rtol=0, atol=1e-6)


@pytest.mark.parametrize("settings", [
    dict(use_actions=True),
    dict(use_actions=False, normalize=False),
    dict(use_actions=True, use_dones=True, gradient_penalty_on_actions=True),
    dict(use_actions=True, num_layers=1, hidden_units=48),
    dict(use_actions=True, num_layers=3, hidden_units=24, gradient_penalty_on_actions=True),
    dict(use_actions=True, gradient_penalty_weight=0.0),
])
def test_hand_written_discriminator_gradients_equal_autograd(settings: dict) -> None:
    """Issue 15: :func:`discriminator_step_gradients` (the loss, the gradient penalty and both their parameter
    gradients written out by hand, penalty's double backward included) gives autograd's losses and
    gradients to float tolerance, on a trained network with the normaliser's clamp active for some inputs."""
    data = _Synthetic(11)
    n = 40
    expert_obs = data.expert(150)
    expert_act = data.rng.uniform(-1, 1, (150, 2)).astype(np.float32)
    dones_kw = {"expert_dones": (data.rng.uniform(size=150) < 0.2).astype(np.float32)} \
        if settings.get("use_dones") else {}
    kwargs = {"hidden_units": 32, "seed": 6, **settings}
    signal = gail.GAILRewardSignal(OBS_DIM, 2, expert_obs, expert_act, **kwargs, **dones_kw)
    for _ in range(30):  # away from the initialisation (estimates not all ~0.5, the silu terms not all linear)
        signal.update_from_policy_batch(data.policy(n), data.rng.uniform(-1, 1, (n, 2)).astype(np.float32),
                                        (data.rng.uniform(size=n) < 0.2).astype(np.float32)
                                        if settings.get("use_dones") else None)
    p_obs = torch.as_tensor(data.policy(n) * 3.0)  # some normalised inputs beyond the clamp at +-5
    e_obs = torch.as_tensor(data.expert(n))
    p_extra = e_extra = None
    if signal.use_actions:
        width = 3 if signal.use_dones else 2
        p_extra = torch.as_tensor(data.rng.uniform(-1, 1, (n, width)).astype(np.float32))
        e_extra = torch.as_tensor(data.rng.uniform(-1, 1, (n, width)).astype(np.float32))
    norm = signal.discriminator.normalizer
    if norm is not None:
        std = torch.sqrt(norm.var_sum / norm.steps).float()
        scaled = (p_obs - norm.mean.float()) / std
        assert bool((scaled.abs() > 5.0).any()) and bool((scaled.abs() < 5.0).any())
    state = signal._torch_gen.get_state()
    reference = signal.autograd_gradients(p_obs, p_extra, e_obs, e_extra)
    ref_grads = [p.grad.clone() for p in signal.discriminator.parameters()]
    signal._torch_gen.set_state(state)
    interp_obs = interp_extra = None
    if signal.gradient_penalty_weight > 0.0:
        interp_obs, interp_extra = signal.interpolate(p_obs, e_obs, p_extra, e_extra)
    hand = gail.discriminator_step_gradients(signal.discriminator, p_obs, p_extra, e_obs, e_extra, interp_obs,
                                             interp_extra, signal.gradient_penalty_weight, signal.epsilon,
                                             signal.gradient_penalty_on_actions)
    torch.testing.assert_close(hand, reference, rtol=1e-5, atol=1e-6)
    if signal.gradient_penalty_weight > 0.0:
        assert float(reference[4]) > 0.0
    for (name, param), ref in zip(signal.discriminator.named_parameters(), ref_grads, strict=True):
        assert param.grad is not None
        scale = float(ref.abs().max())
        assert scale > 0.0, name
        torch.testing.assert_close(param.grad, ref, rtol=1e-4, atol=1e-5 * scale, msg=lambda m, k=name: f"{k}: {m}")


def test_gail_update_and_update_from_policy_batch_agree() -> None:
    """The public two-step form (sample_expert + update) and update_from_policy_batch take the same step."""
    data = _Synthetic(10)
    expert_obs, expert_act = data.expert(100), data.rng.uniform(-1, 1, (100, 2)).astype(np.float32)
    a = gail.GAILRewardSignal(OBS_DIM, 2, expert_obs, expert_act, use_actions=True, hidden_units=32, seed=1)
    b = gail.GAILRewardSignal(OBS_DIM, 2, expert_obs, expert_act, use_actions=True, hidden_units=32, seed=1)
    rng = np.random.default_rng(3)
    for _ in range(5):
        obs, act = data.policy(16), data.rng.uniform(-1, 1, (16, 2)).astype(np.float32)
        batch = b.sample_expert(b._np_rng, 16)
        assert a.update_from_policy_batch(obs, act) == b.update(obs, act, batch.obs, batch.actions)
    with pytest.raises(ValueError):
        a.update_from_policy_batch(np.zeros((0, OBS_DIM), np.float32), np.zeros((0, 2), np.float32), rng=rng)
    for pa, pb in zip(a.discriminator.parameters(), b.discriminator.parameters(), strict=True):
        assert torch.equal(pa, pb)


# ----------------------------------------------------------------------------------------------- BC

class _TinyBoxEnv(gym.Env):
    """4-D observations, 2-D actions in [-1, 1]; never stepped (only the policy is used)."""

    observation_space = spaces.Box(-np.inf, np.inf, (4,), np.float32)
    action_space = spaces.Box(-1.0, 1.0, (2,), np.float32)

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        return np.zeros(4, np.float32), {}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        return np.zeros(4, np.float32), 0.0, False, False, {}


def _policy(seed: int = 0, activation_fn: type[torch.nn.Module] = torch.nn.Tanh) -> object:
    from stable_baselines3 import PPO

    return PPO("MlpPolicy", _TinyBoxEnv(), policy_kwargs=dict(net_arch=[32, 32], activation_fn=activation_fn),
               device="cpu", seed=seed, n_steps=64, batch_size=64).policy


def _demonstration(n: int = 300, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A smooth synthetic expert a = tanh(W obs)."""
    rng = np.random.default_rng(seed)
    w = (0.8 * rng.normal(size=(2, 4))).astype(np.float32)
    obs = rng.normal(size=(n, 4)).astype(np.float32)
    return obs, np.tanh(obs @ w.T).astype(np.float32)


def _mean_action_mse(policy: object, obs: np.ndarray, act: np.ndarray) -> float:
    with torch.no_grad():
        mean = policy.get_distribution(torch.as_tensor(obs)).distribution.mean.numpy()
    return float(np.mean((mean - act) ** 2))


def _value_state(policy: object) -> dict[str, torch.Tensor]:
    return {k: v.detach().clone() for k, v in policy.state_dict().items()
            if k.startswith("mlp_extractor.value_net") or k.startswith("value_net")}


def test_bc_alone_cuts_action_mse_tenfold_and_leaves_value_net() -> None:
    policy = _policy(0)
    obs, act = _demonstration(300)
    before = _mean_action_mse(policy, obs, act)
    values_before = _value_state(policy)
    actor_before = [p.detach().clone() for p in bc.actor_parameters(policy)]
    cloning = bc.BehavioralCloning(policy, obs, act, ppo_learning_rate=3e-3, steps=1_000_000, num_epoch=5,
                                   batch_size=50, seed=0)
    losses = [cloning.update(current_env_step=1000 * k)["loss"] for k in range(30)]
    after = _mean_action_mse(policy, obs, act)
    print(f"BC mean-action MSE {before:.4f} -> {after:.6f} (ratio {before / after:.0f}x)")
    assert after * 10 <= before
    assert losses[-1] < losses[0]
    for key, value in _value_state(policy).items():
        torch.testing.assert_close(value, values_before[key], rtol=0, atol=0)
    assert all(not torch.equal(a, b.detach()) for a, b in zip(actor_before, bc.actor_parameters(policy), strict=True))


def test_bc_optimizer_holds_exactly_the_actor_parameters() -> None:
    policy = _policy(1)
    obs, act = _demonstration(50)
    cloning = bc.BehavioralCloning(policy, obs, act, ppo_learning_rate=3e-4)
    in_optimizer = {id(p) for group in cloning.optimizer.param_groups for p in group["params"]}
    expected = {id(p) for p in policy.mlp_extractor.policy_net.parameters()}
    expected |= {id(p) for p in policy.action_net.parameters()} | {id(policy.log_std)}
    assert in_optimizer == expected
    value = {id(p) for p in policy.mlp_extractor.value_net.parameters()}
    value |= {id(p) for p in policy.value_net.parameters()}
    assert value and not in_optimizer & value
    assert cloning.num_epoch == 3 and cloning.batch_size == 128  # PPO defaults (Table 1)
    custom = bc.BehavioralCloning(policy, obs, act, 3e-4, ppo_num_epoch=7, ppo_batch_size=16)
    assert custom.num_epoch == 7 and custom.batch_size == 16


def test_bc_learning_rate_decays_linearly_to_zero_then_stops() -> None:
    policy = _policy(2)
    obs, act = _demonstration(64)
    cloning = bc.BehavioralCloning(policy, obs, act, ppo_learning_rate=3e-4, strength=0.5, steps=1000,
                                   num_epoch=1, batch_size=32)
    base = 1.5e-4
    for step, expected in [(0, base), (250, 0.75 * base), (500, 0.5 * base), (900, 0.1 * base)]:
        stats = cloning.update(step)
        assert math.isclose(stats["learning_rate"], expected, rel_tol=1e-12)
        assert all(math.isclose(g["lr"], expected, rel_tol=1e-12) for g in cloning.optimizer.param_groups)
        assert stats["num_batches"] == 2 and stats["loss"] > 0
    snapshot = {k: v.clone() for k, v in policy.state_dict().items()}
    for step in (1000, 1001, 5000):
        stats = cloning.update(step)
        assert stats["learning_rate"] == 0.0 and stats["loss"] == 0.0 and stats["num_batches"] == 0
    for key, value in policy.state_dict().items():
        assert torch.equal(value, snapshot[key]), key
    constant = bc.BehavioralCloning(policy, obs, act, ppo_learning_rate=3e-4, steps=0, num_epoch=1)
    assert constant.update(10**9)["learning_rate"] == 3e-4  # steps = 0: constant (ML-Agents)


@pytest.mark.parametrize(("samples_per_update", "batch_size", "num_epoch", "batches"),
                         [(64, 32, 2, [32, 32, 32, 32]), (0, 100, 2, [100] * 6), (20, 32, 1, [20]),
                          (1000, 128, 1, [128, 128])])
def test_bc_samples_per_update(samples_per_update: int, batch_size: int, num_epoch: int, batches: list[int]) -> None:
    policy = _policy(3)
    obs, act = _demonstration(300)
    transformed: list[np.ndarray] = []
    seen: list[np.ndarray] = []

    def record(o: np.ndarray) -> np.ndarray:
        transformed.append(o.copy())
        return o

    cloning = bc.BehavioralCloning(policy, obs, act, ppo_learning_rate=3e-4, samples_per_update=samples_per_update,
                                   num_epoch=num_epoch, batch_size=batch_size, obs_transform=record)
    gradients = cloning._gradients

    def spy(o: torch.Tensor, target: torch.Tensor) -> torch.Tensor:  # every minibatch, as the policy gets it
        seen.append(o.detach().numpy().copy())
        return gradients(o, target)

    cloning._gradients = spy
    stats = cloning.update(0)
    assert len(transformed) == 1 and np.array_equal(transformed[0], obs)  # once per update, all demonstrations
    assert [len(o) for o in seen] == batches
    assert stats["num_samples"] == sum(batches) and stats["num_batches"] == len(batches)
    if samples_per_update == 0:  # every demonstration once per epoch
        per_epoch = np.concatenate(seen[:3])
        assert len({row.tobytes() for row in per_epoch}) == 300


def test_bc_uses_reparameterised_sample_and_is_seeded() -> None:
    obs, act = _demonstration(40)
    p1, p2 = _policy(4), _policy(4)
    c1 = bc.BehavioralCloning(p1, obs, act, 3e-4, seed=5, num_epoch=1, batch_size=40)
    c2 = bc.BehavioralCloning(p2, obs, act, 3e-4, seed=5, num_epoch=1, batch_size=40)
    l1 = c1.loss(obs, act)
    l1.backward()
    assert p1.log_std.grad is not None and torch.any(p1.log_std.grad != 0)  # the noise path reaches log_std
    assert math.isclose(l1.item(), c2.loss(obs, act).item(), rel_tol=1e-6)
    # the loss is the MSE of mu + sigma xi, not of the mean: raising sigma raises it
    with torch.no_grad():
        mean = p1.get_distribution(torch.as_tensor(obs)).distribution.mean
    mean_mse = float(torch.mean((mean - torch.as_tensor(act)) ** 2))
    with torch.no_grad():
        p2.log_std.fill_(1.0)
    assert c2.loss(obs, act).item() > mean_mse + 1.0
    s = c1.state_dict()
    c1.update(0)
    c1.load_state_dict(s)
    assert c1.current_learning_rate == 3e-4


def test_bc_clip_actions_option() -> None:
    policy = _policy(5)
    obs = np.zeros((16, 4), np.float32)
    act = np.ones((16, 2), np.float32)
    clipped = bc.BehavioralCloning(policy, obs, act, 3e-4, clip_actions=True, seed=0)
    raw = bc.BehavioralCloning(policy, obs, act, 3e-4, clip_actions=False, seed=0)
    with torch.no_grad():
        policy.action_net.bias.fill_(3.0)  # mean far above the bound: the clipped sample is ~1
        policy.log_std.fill_(-5.0)
    assert clipped.loss(obs, act).item() < 1e-6
    assert raw.loss(obs, act).item() > 3.0


def test_bc_rejects_bad_demonstrations() -> None:
    policy = _policy(6)
    obs, act = _demonstration(10)
    with pytest.raises(ValueError):
        bc.BehavioralCloning(policy, obs, act[:, :1], 3e-4)
    with pytest.raises(ValueError):
        bc.BehavioralCloning(policy, obs[:0], act[:0], 3e-4)
    bad = act.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError):
        bc.BehavioralCloning(policy, obs, bad, 3e-4)


class _ReferenceBC:
    """The straightforward BC update (the implementation before issue 15's speed-up, kept as the reference):
    the numpy obs_transform per minibatch, ``obs_to_tensor``, SB3's ``get_distribution`` (a Normal),
    ``Normal.mean + Normal.stddev * xi``, single-tensor Adam, ``loss.item()`` per minibatch."""

    def __init__(self, policy: object, obs: np.ndarray, act: np.ndarray, lr: float, num_epoch: int,
                 batch_size: int, samples_per_update: int = 0, seed: int = 0, clip_actions: bool = False,
                 obs_transform: object = None) -> None:
        self.policy, self.obs, self.act = policy, obs.astype(np.float32), act.astype(np.float32)
        self.num_epoch, self.batch_size, self.samples_per_update = num_epoch, batch_size, samples_per_update
        self.clip_actions, self.obs_transform = clip_actions, obs_transform
        self.optimizer = torch.optim.Adam(bc.actor_parameters(policy), lr=lr, foreach=False)
        self.rng = np.random.default_rng(seed)
        self.gen = torch.Generator(device="cpu").manual_seed(seed)
        self.low = torch.as_tensor(policy.action_space.low, dtype=torch.float32)
        self.high = torch.as_tensor(policy.action_space.high, dtype=torch.float32)

    def loss(self, obs: np.ndarray, actions: np.ndarray) -> torch.Tensor:
        if self.obs_transform is not None:
            obs = np.asarray(self.obs_transform(obs), dtype=np.float32)
        obs_t, _ = self.policy.obs_to_tensor(obs)
        normal = self.policy.get_distribution(obs_t).distribution
        xi = torch.randn(normal.mean.shape, generator=self.gen)
        sampled = normal.mean + normal.stddev * xi
        if self.clip_actions:
            sampled = torch.clamp(sampled, self.low, self.high)
        return torch.nn.functional.mse_loss(sampled, torch.as_tensor(actions, dtype=torch.float32))

    def update(self) -> float:
        self.policy.set_training_mode(True)
        losses = []
        n_demo = self.obs.shape[0]
        n = n_demo if self.samples_per_update == 0 else min(self.samples_per_update, n_demo)
        b = min(self.batch_size, n)
        for _ in range(self.num_epoch):
            perm = self.rng.permutation(n_demo)
            for i in range(n // b):
                idx = perm[i * b:(i + 1) * b]
                loss = self.loss(self.obs[idx], self.act[idx])
                self.optimizer.zero_grad(set_to_none=True)
                loss.backward()
                self.optimizer.step()
                losses.append(float(loss.item()))
        return float(np.mean(losses))


@pytest.mark.parametrize(("clip_actions", "samples_per_update", "transform", "activation", "by_hand"),
                         [(False, 0, True, "Tanh", True), (True, 0, False, "Tanh", True),
                          (False, 70, True, "Tanh", True), (False, 0, True, "SiLU", True),
                          (True, 0, True, "ReLU", True), (True, 0, True, "SiLU", False)])
def test_bc_update_equals_the_reference_implementation(clip_actions: bool, samples_per_update: int,
                                                       transform: bool, activation: str, by_hand: bool) -> None:
    """Issue 15: the fast update (tensors once, one transform per update, no Normal, fused Adam, the MLP actor's
    gradients by hand or, ``by_hand=False``, by autograd) is the straightforward one up to float rounding:
    same minibatch order, same noise, parameters within 1e-6."""
    obs, act = _demonstration(224, seed=3)
    act = (1.3 * act).astype(np.float32)  # some targets outside the bounds, so clipping matters
    mean, std = obs.mean(0) + 0.2, obs.std(0) * 1.5

    def normalize(o: np.ndarray) -> np.ndarray:  # VecNormalize.normalize_obs's row-wise form
        return np.clip((o - mean) / np.sqrt(std**2 + 1e-8), -5.0, 5.0).astype(np.float32)

    activation_fn = getattr(torch.nn, activation)
    fast_policy, ref_policy = _policy(7, activation_fn), _policy(7, activation_fn)
    kwargs = dict(num_epoch=3, batch_size=32, samples_per_update=samples_per_update, seed=11,
                  clip_actions=clip_actions, obs_transform=normalize if transform else None)
    fast = bc.BehavioralCloning(fast_policy, obs, act, ppo_learning_rate=1e-3, steps=0, **kwargs)
    assert fast._mlp is not None  # a plain MLP actor: the gradients by hand unless switched off
    if not by_hand:
        fast._mlp = None
    reference = _ReferenceBC(ref_policy, obs, act, lr=1e-3, **kwargs)
    for _ in range(6):
        stats = fast.update(0)
        ref_loss = reference.update()
        assert math.isclose(stats["loss"], ref_loss, rel_tol=1e-5)
    moved = 0.0
    for (name, p_fast), p_ref, p_init in zip(fast_policy.named_parameters(), ref_policy.parameters(),
                                             _policy(7, activation_fn).parameters(), strict=True):
        torch.testing.assert_close(p_fast, p_ref, rtol=0, atol=1e-6, msg=lambda m, n=name: f"{n}: {m}")
        moved = max(moved, float((p_ref - p_init).detach().abs().max()))
    assert moved > 1e-3  # the updates did change the actor (the comparison is not between untouched weights)
    # the loss on a fixed batch agrees too (same noise from equal generator states)
    torch.testing.assert_close(fast.loss(obs[:40], act[:40]), reference.loss(obs[:40], act[:40]), rtol=0, atol=1e-6)


@pytest.mark.parametrize(("activation", "clip_actions", "net_arch"),
                         [("SiLU", False, [32, 32]), ("Tanh", True, [32, 32]), ("ReLU", False, [16]),
                          ("SiLU", True, [24, 16, 8])])
def test_bc_scripted_update_is_the_step_by_step_update_bit_for_bit(activation: str, clip_actions: bool,
                                                                   net_arch: list[int],
                                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    """Issue 15: a whole update's minibatch steps in one TorchScript call (from the second update on, once the
    fused Adam state exists) give the step-by-step path's parameters, optimiser state, gradients, losses and
    generator states exactly."""
    from stable_baselines3 import PPO

    obs, act = _demonstration(245, seed=5)
    act = (1.2 * act).astype(np.float32)

    def policy() -> object:
        kwargs = dict(net_arch=net_arch, activation_fn=getattr(torch.nn, activation))
        return PPO("MlpPolicy", _TinyBoxEnv(), policy_kwargs=kwargs, device="cpu", seed=4, n_steps=64,
                   batch_size=64).policy

    def normalize(o: np.ndarray) -> np.ndarray:
        return np.clip((o - 0.1) / 1.3, -5.0, 5.0).astype(np.float32)

    kernel = bc.torchscript(bc._mlp_update_steps)
    assert isinstance(kernel, torch.jit.ScriptFunction)  # compiled, not the plain-Python fallback
    calls: list[int] = []

    def counted(*args: object) -> object:
        calls.append(1)
        return kernel(*args)

    monkeypatch.setattr(bc, "torchscript", lambda fn: counted)
    made = []
    for scripted in (True, False):
        cloning = bc.BehavioralCloning(policy(), obs, act, ppo_learning_rate=1e-3, steps=0, num_epoch=3,
                                       batch_size=32, seed=9, clip_actions=clip_actions, obs_transform=normalize)
        cloning.use_scripted = scripted
        made.append((cloning, [cloning.update(0) for _ in range(5)]))
    (fast, fast_stats), (slow, slow_stats) = made
    assert len(calls) == 4  # the first update creates Adam's state step by step, the other four are scripted
    assert fast_stats == slow_stats
    for p_fast, p_slow in zip(fast.parameters, slow.parameters, strict=True):
        assert torch.equal(p_fast, p_slow)
        assert torch.equal(p_fast.grad, p_slow.grad)
        for key, value in slow.optimizer.state[p_slow].items():
            assert torch.equal(fast.optimizer.state[p_fast][key], value), key
    assert torch.equal(fast._torch_gen.get_state(), slow._torch_gen.get_state())
    assert fast._rng.bit_generator.state == slow._rng.bit_generator.state


def test_checkpoints_from_the_single_tensor_optimizer_load_into_the_fused_one() -> None:
    """A bc.pt / gail.pt written before issue 15 (Adam's single-tensor default) still loads, keeps its moments
    and continues on the fused implementation."""
    obs, act = _demonstration(64)
    cloning = bc.BehavioralCloning(_policy(8), obs, act, 3e-4, batch_size=32, num_epoch=1)
    signal = gail.GAILRewardSignal(4, 2, obs, act, use_actions=True, hidden_units=16)
    for module, step in ((cloning, lambda: cloning.update(0)),
                         (signal, lambda: signal.update_from_policy_batch(obs[:16], act[:16]))):
        step()
        state = module.state_dict()
        for group in state["optimizer"]["param_groups"]:
            group["fused"], group["foreach"] = None, None
        module.load_state_dict(state)
        assert all(g["fused"] is True and not g["foreach"] for g in module.optimizer.param_groups)
        moments = [s["exp_avg"].clone() for s in module.optimizer.state.values()]
        assert moments and all(torch.any(m != 0) for m in moments)
        step()


def test_fused_adam_step_is_the_fused_optimizer_step_bit_for_bit() -> None:
    """hapticsim.il.optim.fused_adam_step calls Adam's fused kernels directly: the same parameters and moments as
    optimizer.step(), exactly, over several steps (the first one with Adam's own state initialisation); other
    optimisers, several groups and parameters without a gradient are handled as optimizer.step() does."""
    from hapticsim.il.optim import fused_adam_step

    def make(kind: str) -> tuple[list[torch.nn.Parameter], torch.optim.Optimizer]:
        gen = torch.Generator().manual_seed(3)
        params = [torch.nn.Parameter(torch.randn(shape, generator=gen)) for shape in ((5, 4), (4,), (3,))]
        if kind == "sgd":
            return params, torch.optim.SGD(params, lr=0.1, momentum=0.9)
        if kind == "groups":
            return params, torch.optim.Adam([{"params": params[:2]}, {"params": params[2:], "lr": 1e-2}],
                                            lr=1e-3, fused=True)
        return params, torch.optim.Adam(params, lr=1e-3, eps=1e-5, weight_decay=0.01 if kind == "decay" else 0.0,
                                        fused=kind != "single")

    for kind in ("fused", "decay", "single", "sgd", "groups"):
        (fast, fast_opt), (ref, ref_opt) = make(kind), make(kind)
        for step in range(5):
            gen = torch.Generator().manual_seed(step)
            for p_fast, p_ref in zip(fast, ref, strict=True):
                grad = torch.randn(p_fast.shape, generator=gen)
                p_fast.grad, p_ref.grad = grad.clone(), grad.clone()
            if step == 3:  # a parameter without a gradient is left alone
                fast[1].grad = ref[1].grad = None
            fused_adam_step(fast_opt)
            ref_opt.step()
            for p_fast, p_ref in zip(fast, ref, strict=True):
                assert torch.equal(p_fast, p_ref), (kind, step)
        for p_fast, p_ref in zip(fast, ref, strict=True):
            for key, value in ref_opt.state[p_ref].items():
                assert torch.equal(fast_opt.state[p_fast][key], value), (kind, key)


def test_optimisers_work_without_importing_dynamo_until_something_else_does() -> None:
    """hapticsim.il.optim.defer_dynamo_import: constructing, stepping (fused_adam_step, the first step included),
    checkpointing and loading an Adam no longer import torch._dynamo (about 1 s of a run's start-up); once
    something imports it, the methods go through torch's own dynamo-disabling wrapper again. In a fresh
    interpreter, since this test process has imported dynamo long ago."""
    import subprocess

    script = """
import sys, torch
from hapticsim.il.optim import _DynamoOnDemand, defer_dynamo_import, fused_adam_step
assert "torch._dynamo" not in sys.modules
assert defer_dynamo_import() == 4
params = [torch.nn.Parameter(torch.ones(3)), torch.nn.Parameter(torch.zeros(2, 2))]
opt = torch.optim.Adam(params, lr=1e-2, fused=True)
for _ in range(3):
    for p in params:
        p.grad = torch.full_like(p, 0.5)
    fused_adam_step(opt)
opt.zero_grad()
state = opt.state_dict()
opt.load_state_dict(state)
assert int(opt.state[params[0]]["step"]) == 3
assert "torch._dynamo" not in sys.modules, "dynamo imported"
import torch._dynamo
fn = torch.optim.Optimizer.state_dict.__wrapped__
assert isinstance(getattr(fn, "__dynamo_disable"), _DynamoOnDemand)
opt.state_dict()
assert not isinstance(getattr(fn, "__dynamo_disable"), _DynamoOnDemand)  # torch's own wrapper from now on
assert defer_dynamo_import() == 0
print("ok")
"""
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=False)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr[-2000:]
