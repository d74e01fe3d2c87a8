"""hapticsim: haptic contact simulation for force-based imitation learning of pipe insertion.

The C++ core (``hapticsim._core``) holds the pipe geometry, the FCL contact query, the Bullet ray
caster (surface normals, 64-ray visual sensor) and the paper's Eq. 1-11 force and reward model.

Importing the package registers the Gymnasium environment ``hapticsim/PipeInsertion-v0`` (``hapticsim.envs``).
"""

from __future__ import annotations

import hapticsim.envs  # noqa: F401  registers hapticsim/PipeInsertion-v0 with Gymnasium
from hapticsim import _core
from hapticsim._core import (
    ContactQuery,
    ContactRequest,
    ContactResult,
    HapticStep,
    HapticStepParams,
    HapticStepState,
    InnerPipeParams,
    OuterPipeParams,
    PipeScene,
    PipeSceneParams,
)

__version__: str = _core.__version__

__all__ = [
    "ContactQuery",
    "ContactRequest",
    "ContactResult",
    "HapticStep",
    "HapticStepParams",
    "HapticStepState",
    "InnerPipeParams",
    "OuterPipeParams",
    "PipeScene",
    "PipeSceneParams",
    "__version__",
]
