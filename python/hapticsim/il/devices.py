"""The torch device a run trains or a policy runs on, checked before anything is built.

``torch.device("bogus")`` raises a bare ``RuntimeError`` deep inside stable-baselines3, and SB3 silently
falls back to the CPU when CUDA is asked for but absent (so a manifest would record "cuda" for a CPU run).
:func:`resolve_device` refuses both with a :class:`~hapticsim.errors.DeviceError` and returns the device
that will really be used, which is what a run's manifest records.
"""

from __future__ import annotations

import torch

from hapticsim.errors import DeviceError

__all__ = ["resolve_device"]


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
