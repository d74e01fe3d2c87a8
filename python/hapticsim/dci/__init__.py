"""Data collection through interaction (paper Sec. 3.1-3.4): haptic devices, a simulated expert operator
and the 1 kHz loop that records demonstrations.

- :mod:`hapticsim.dci.device`: ``HapticDevice`` (the interface a real device implements) and
  ``SimulatedPandaDevice`` (a gravity-compensated Panda whose handle is the environment's handle).
- :mod:`hapticsim.dci.operator`: ``OperatorStyle`` and ``SimulatedExpertOperator``.
- :mod:`hapticsim.dci.loop`: ``run_demonstration`` (held force per decision step over the C++
  ``HapticLoop``'s 1 kHz ticks, safe feedback, recording).
"""

from __future__ import annotations

from hapticsim.dci.device import DeviceReading, HapticDevice, SimulatedPandaDevice, default_base_pose
from hapticsim.dci.loop import ARRAY_KEYS, run_demonstration
from hapticsim.dci.operator import OperatorStyle, SimulatedExpertOperator

__all__ = [
    "ARRAY_KEYS",
    "DeviceReading",
    "HapticDevice",
    "OperatorStyle",
    "SimulatedExpertOperator",
    "SimulatedPandaDevice",
    "default_base_pose",
    "run_demonstration",
]
