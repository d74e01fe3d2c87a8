"""Adam's fused step without the Python around it: :func:`fused_adam_step` (issue 15).

The learner takes thousands of optimiser steps on small networks (BC's 32-sample minibatches, GAIL's and
PPO's 128-sample ones), where ``torch.optim.Adam.step`` spends more time in its Python bookkeeping
(hooks, the profiler's record_function, regrouping the tensors by device and dtype, per-parameter state
lookups) than in its one fused kernel. :func:`fused_adam_step` calls the same two kernels Adam's fused
implementation calls (``_foreach_add_`` on the step counts, then ``_fused_adam_``) with the same
arguments, so the update is bit for bit ``optimizer.step()``'s; anything outside that plain case goes
through ``optimizer.step()`` itself. The first step creates Adam's state with Adam's own ``_init_group`` (what
``step()`` does first) instead of ``step()``, which imports ``torch._dynamo`` (:func:`defer_dynamo_import`).
:func:`fused_adam_state` gives the same kernel arguments to a caller
that runs the kernels itself (BC's scripted update, :mod:`hapticsim.il.bc`).

The per-parameter state lists are looked up once per optimiser and reused while the optimiser keeps the
same ``state`` and parameter list objects (``load_state_dict`` replaces both, which starts a new lookup);
the fused kernel updates the state tensors in place, so the lists stay valid between steps.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any, NamedTuple
from weakref import WeakKeyDictionary

import torch
import torch._compile
from torch.optim.optimizer import _global_optimizer_post_hooks, _global_optimizer_pre_hooks

__all__ = ["FusedAdamState", "defer_dynamo_import", "fused_adam_state", "fused_adam_step"]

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


def _plain_group(optimizer: torch.optim.Optimizer) -> dict[str, Any] | None:
    """The one parameter group of a plain fused ``torch.optim.Adam`` without step hooks (:func:`fused_adam_state`'s
    conditions but the state), else None."""
    groups = optimizer.param_groups
    if (type(optimizer) is not torch.optim.Adam or len(groups) != 1 or optimizer._optimizer_step_pre_hooks
            or optimizer._optimizer_step_post_hooks or _global_optimizer_pre_hooks or _global_optimizer_post_hooks):
        return None
    group = groups[0]
    if not group.get("fused") or any(group.get(k, v) != v for k, v in _PLAIN.items()) or \
            not isinstance(group["lr"], float) or not group["params"]:
        return None
    return group


def fused_adam_state(optimizer: torch.optim.Optimizer) -> FusedAdamState | None:
    """The fused kernels' arguments for ``optimizer`` when :func:`fused_adam_step` can take its direct path for a
    step in which every parameter has a gradient: exactly ``torch.optim.Adam``, one group, ``fused`` on, no
    amsgrad, maximize, capturable, differentiable or decoupled weight decay, a float learning rate, no step
    hooks, every parameter already stepped once (its state exists), dense CPU tensors of one dtype. None
    otherwise."""
    group = _plain_group(optimizer)
    if group is None:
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
    for every parameter; at the first step (no state yet) Adam's own ``_init_group`` creates the state first.
    Otherwise (a parameter without a gradient, say) it is ``optimizer.step()``.
    """
    adam = fused_adam_state(optimizer)
    if adam is None:
        group = _plain_group(optimizer)
        init = getattr(optimizer, "_init_group", None)
        if group is None or init is None or any(p.grad is None for p in group["params"]):
            optimizer.step()
            return
        # the first step: Adam's own lazy state initialisation (what step() runs first), without step()'s
        # import of torch._dynamo (about 1 s; see defer_dynamo_import)
        init(group, [], [], [], [], [], [])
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


class _DynamoOnDemand:
    """Stands in for the ``torch._dynamo.disable`` wrapper that ``torch._disable_dynamo`` caches on ``fn`` at its
    first call: while ``torch._dynamo`` is not imported it calls ``fn`` itself (nothing can be compiling then, so
    disabling dynamo changes nothing); once it is, it steps aside and lets torch's own wrapper do its work."""

    def __init__(self, wrapper: Callable[..., Any], fn: Callable[..., Any]) -> None:
        self.wrapper, self.fn = wrapper, fn

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        if "torch._dynamo" not in sys.modules:
            return self.fn(*args, **kwargs)
        if getattr(self.fn, "__dynamo_disable", None) is self:
            delattr(self.fn, "__dynamo_disable")  # the wrapper builds and caches the real one now
        return self.wrapper(*args, **kwargs)


def defer_dynamo_import() -> int:
    """Keep constructing, checkpointing and loading optimisers from importing ``torch._dynamo`` (about 1 CPU s
    of a run's start-up on this machine, more than any other import): ``torch.optim.Optimizer``'s
    ``add_param_group``, ``state_dict``, ``load_state_dict`` and ``zero_grad`` are wrapped by
    ``torch._disable_dynamo``, which imports dynamo at their first call only to exclude them from
    ``torch.compile``. Where that wrapper is the one this torch has (``torch._compile``), its cached slot is filled
    with :class:`_DynamoOnDemand`: the method runs directly until something else imports dynamo, and as torch
    wrote it from then on. Returns the number of methods so prepared (0 when dynamo is already imported or the
    wrappers differ: nothing changes then). :func:`fused_adam_step` avoids ``step()``'s own import."""
    if "torch._dynamo" in sys.modules:
        return 0
    count = 0
    for name in ("add_param_group", "state_dict", "load_state_dict", "zero_grad"):
        wrapper = getattr(torch.optim.Optimizer, name, None)
        code = getattr(wrapper, "__code__", None)
        closure = getattr(wrapper, "__closure__", None)
        if wrapper is None or code is None or closure is None or code.co_filename != torch._compile.__file__:
            continue
        cells = dict(zip(code.co_freevars, (cell.cell_contents for cell in closure), strict=True))
        fn = cells.get("fn")
        if not callable(fn) or "recursive" not in cells:
            continue
        if not isinstance(getattr(fn, "__dynamo_disable", None), _DynamoOnDemand):
            if getattr(fn, "__dynamo_disable", None) is not None:
                continue
            setattr(fn, "__dynamo_disable", _DynamoOnDemand(wrapper, fn))  # noqa: B010 - the name torch reads
        count += 1
    return count
