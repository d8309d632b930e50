"""The errors and warnings of ``robots``.

``RobotError`` is a ``ValueError``: bad input (an unknown robot name, a bad configuration q, a
bad robot description file or URDF). Its message names the field and the value at fault.
``RobotWarning`` says that something was derived or looks like a placeholder (joint limits
of +-2 pi or more, efforts of 1000 N m or more) and how to set it.
"""

from __future__ import annotations

__all__ = ["RobotError", "RobotWarning"]


class RobotError(ValueError):
    """Bad input to ``robots``: the message names the field and the value."""


class RobotWarning(UserWarning):
    """A value that ``robots`` had to guess or that looks like a placeholder."""
