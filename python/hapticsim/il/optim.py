"""Adam's fused step without the Python around it: :func:`fused_adam_step` (issue 15).

The learner takes thousands of optimiser steps on small networks (BC's 32-sample minibatches, GAIL's and
PPO's 128-sample ones), where ``torch.optim.Adam.step`` spends more time in its Python bookkeeping
(hooks, the profiler's record_function, regrouping the tensors by device and dtype, per-parameter state
lookups) than in its one fused kernel. :func:`fused_adam_step` calls the same two kernels Adam's fused
implementation calls (``_foreach_add_`` on the step counts, then ``_fused_adam_``) with the same
arguments, so the update is bit for bit ``optimizer.step()``'s; anything outside that plain case goes
through ``optimizer.step()`` itself. :func:`fused_adam_state` gives the same kernel arguments to a caller
that runs the kernels itself (BC's scripted update, :mod:`hapticsim.il.bc`).

The per-parameter state lists are looked up once per optimiser and reused while the optimiser keeps the
same ``state`` and parameter list objects (``load_state_dict`` replaces both, which starts a new lookup);
the fused kernel updates the state tensors in place, so the lists stay valid between steps.
"""

from __future__ import annotations

from typing import NamedTuple
from weakref import WeakKeyDictionary

import torch
from torch.optim.optimizer import _global_optimizer_post_hooks, _global_optimizer_pre_hooks

__all__ = ["FusedAdamState", "fused_adam_state", "fused_adam_step"]

_PLAIN = {"amsgrad": False, "maximize": False, "capturable": False, "differentiable": False,
          "decoupled_weight_decay": False}


class FusedAdamState(NamedTuple):
    """The arguments of Adam's fused kernels for one plain parameter group (every parameter's state exists)."""

    params: list[torch.Tensor]
    exp_avgs: list[torch.Tensor]
    exp_avg_sqs: list[torch.Tensor]
    steps: list[torch.Tensor]
    lr: float
    beta1: float
    beta2: float
    weight_decay: float
    eps: float


# optimiser -> (its state object, its parameter list object, the lists): valid while both objects are the same
_Lists = tuple[list[torch.Tensor], list[torch.Tensor], list[torch.Tensor]]  # exp_avgs, exp_avg_sqs, steps
_CACHE: WeakKeyDictionary[torch.optim.Optimizer, tuple[object, object, _Lists]] = WeakKeyDictionary()


def _state_lists(optimizer: torch.optim.Optimizer, params: list[torch.Tensor]) -> _Lists | None:
    """(exp_avgs, exp_avg_sqs, steps) of every parameter in ``params`` (one group), or None when a parameter has
    no state yet or is not a dense CPU tensor of the group's one dtype."""
    state = optimizer.state
    cached = _CACHE.get(optimizer)
    if cached is not None and cached[0] is state and cached[1] is params and len(state) == len(params):
        return cached[2]
    exp_avgs: list[torch.Tensor] = []
    exp_avg_sqs: list[torch.Tensor] = []
    steps: list[torch.Tensor] = []
    dtype = params[0].dtype if params else None
    for p in params:
        s = state.get(p)
        if not s or p.dtype != dtype or p.device.type != "cpu" or p.is_sparse:
            return None
        exp_avgs.append(s["exp_avg"])
        exp_avg_sqs.append(s["exp_avg_sq"])
        steps.append(s["step"])
    lists: _Lists = (exp_avgs, exp_avg_sqs, steps)
    _CACHE[optimizer] = (state, params, lists)
    return lists


def fused_adam_state(optimizer: torch.optim.Optimizer) -> FusedAdamState | None:
    """The fused kernels' arguments for ``optimizer`` when :func:`fused_adam_step` can take its direct path for a
    step in which every parameter has a gradient: exactly ``torch.optim.Adam``, one group, ``fused`` on, no
    amsgrad, maximize, capturable, differentiable or decoupled weight decay, a float learning rate, no step
    hooks, every parameter already stepped once (its state exists), dense CPU tensors of one dtype. None
    otherwise."""
    groups = optimizer.param_groups
    if (type(optimizer) is not torch.optim.Adam or len(groups) != 1 or optimizer._optimizer_step_pre_hooks
            or optimizer._optimizer_step_post_hooks or _global_optimizer_pre_hooks or _global_optimizer_post_hooks):
        return None
    group = groups[0]
    if not group.get("fused") or any(group.get(k, v) != v for k, v in _PLAIN.items()) or \
            not isinstance(group["lr"], float) or not group["params"]:
        return None
    lists = _state_lists(optimizer, group["params"])
    if lists is None:
        return None
    beta1, beta2 = group["betas"]
    exp_avgs, exp_avg_sqs, steps = lists
    return FusedAdamState(group["params"], exp_avgs, exp_avg_sqs, steps, lr=group["lr"], beta1=float(beta1),
                          beta2=float(beta2), weight_decay=group["weight_decay"], eps=group["eps"])


@torch.no_grad()
def fused_adam_step(optimizer: torch.optim.Optimizer) -> None:
    """``optimizer.step()`` for a ``torch.optim.Adam(..., fused=True)`` with one parameter group on CPU tensors.

    The direct path needs what :func:`fused_adam_state` needs, and dense gradients of the parameters' dtype
    for every parameter; otherwise (the first step included, or a parameter without a gradient) it is
    ``optimizer.step()``.
    """
    adam = fused_adam_state(optimizer)
    if adam is None:
        optimizer.step()
        return
    grads = [p.grad for p in adam.params]
    dtype = adam.params[0].dtype
    if any(g is None or g.is_sparse or g.dtype != dtype for g in grads):
        optimizer.step()
        return
    torch._foreach_add_(adam.steps, 1)
    torch._fused_adam_(adam.params, grads, adam.exp_avgs, adam.exp_avg_sqs, [], adam.steps, amsgrad=False,  # type: ignore[arg-type]
                       lr=adam.lr, beta1=adam.beta1, beta2=adam.beta2, weight_decay=adam.weight_decay, eps=adam.eps,
                       maximize=False, grad_scale=None, found_inf=None)
