"""The torch device a run trains or a policy runs on, checked before anything is built.

``torch.device("bogus")`` raises a bare ``RuntimeError`` deep inside stable-baselines3, and SB3 silently
falls back to the CPU when CUDA is asked for but absent (so a manifest would record "cuda" for a CPU run).
:func:`resolve_device` refuses both with a :class:`~hapticsim.errors.DeviceError` and returns the device
that will really be used, which is what a run's manifest records.

Torch threads: :data:`DEFAULT_TORCH_THREADS` per run (one). The learner's networks are small (2 x 128
policy, 2 x 256 discriminator, minibatches of 32-128 rows): a second intra-op thread gains little on them,
while torch's own default (one thread per core) makes two runs on a 2-core machine run four busy threads
on two cores, each slower than alone. :func:`torch_threads` sets a run's count for its duration.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

import torch

from hapticsim.errors import DeviceError, UsageError

__all__ = ["DEFAULT_TORCH_THREADS", "check_torch_threads", "resolve_device", "torch_threads"]

DEFAULT_TORCH_THREADS = 1
"""Torch intra-op threads of a training run unless told otherwise (module docstring)."""


def check_torch_threads(threads: object) -> int:
    """``threads`` as an int >= 1; UsageError naming the field otherwise."""
    if isinstance(threads, bool) or not isinstance(threads, int) or threads < 1:
        raise UsageError(f"torch_threads: expected an integer >= 1, got {threads!r}")
    return threads


@contextmanager
def torch_threads(threads: int | None) -> Iterator[int]:
    """Within the block torch runs ``threads`` intra-op threads (None: as the caller set it); the previous
    count is restored afterwards. Yields the count in effect."""
    previous = torch.get_num_threads()
    if threads is not None and check_torch_threads(threads) != previous:
        torch.set_num_threads(threads)
    try:
        yield torch.get_num_threads()
    finally:
        if torch.get_num_threads() != previous:
            torch.set_num_threads(previous)


def resolve_device(device: str | torch.device) -> str:
    """``device`` as the string torch uses (``"cpu"``, ``"cuda:0"``, ...); ``"auto"`` (SB3's) is CUDA when it is
    available, else the CPU. Raises DeviceError for a name torch does not know or a device this machine
    lacks."""
    if isinstance(device, str) and device.strip().lower() == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    try:
        dev = torch.device(device)
    except (RuntimeError, TypeError, ValueError):
        raise DeviceError(f"device: {str(device)[:80]!r} is not a torch device (expected cpu, cuda, cuda:N, mps or "
                          "auto)") from None
    if dev.type == "cuda":
        if not torch.cuda.is_available():
            raise DeviceError(f"device: {str(device)[:80]!r} asked for, but CUDA is not available on this machine "
                              f"(torch {torch.__version__}); use --device cpu")
        if dev.index is not None and dev.index >= torch.cuda.device_count():
            raise DeviceError(f"device: {str(device)!r} asked for, but this machine has "
                              f"{torch.cuda.device_count()} CUDA device(s)")
    elif dev.type == "mps":
        if not torch.backends.mps.is_available():
            raise DeviceError(f"device: {str(device)!r} asked for, but MPS is not available on this machine")
    elif dev.type != "cpu":
        raise DeviceError(f"device: {str(device)[:80]!r} is not supported (expected cpu, cuda, cuda:N, mps or auto)")
    return str(dev)
