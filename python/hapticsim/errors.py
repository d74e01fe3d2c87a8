"""The project's own error types: a user's mistake or a file that cannot be used, as opposed to a bug.

Each message is one line naming the file, key or argument and the reason, so that a command-line front end
can print it as it is (and show the traceback only when asked). Every class here also derives from
``ValueError`` where the error is a refused value, so that code catching ``ValueError`` keeps working.
"""

from __future__ import annotations

__all__ = ["ArtifactError", "DeviceError", "HapticsimError", "UsageError"]


class HapticsimError(Exception):
    """Base of every error hapticsim raises on purpose for a user's input (files, configurations, arguments)."""


class ArtifactError(HapticsimError, ValueError):
    """A run's file (model zip, normaliser statistics, checkpoint, manifest) is missing, damaged or refused;
    the message names the file."""


class UsageError(HapticsimError, ValueError):
    """An argument, or a combination of arguments, that cannot be used (an unknown group, a run folder that
    already holds another run, a resume with other settings); the message names the argument."""


class DeviceError(HapticsimError, ValueError):
    """A torch device that does not exist or is not available on this machine (``--device``)."""
