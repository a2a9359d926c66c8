"""
The C extension of the three-joint hot path (``_fast3``), or the pure-Python fallback.

:mod:`puma_sim_bridge._fast3` computes the AT2's physics substep and its friction solve bit
for bit as :mod:`puma_sim_bridge.model` and :mod:`puma_sim_bridge.friction` do in Python,
several times faster.  It is built by ``colcon build`` (setup.py); the sources alone, as the
unit tier runs them, have no extension and take the Python code.

``PUMA_SIM_PURE_PYTHON=1`` in the environment at import forces the Python code, and so does
setting :data:`enabled` to ``False`` (the tests compare both paths in one process): each
:class:`~puma_sim_bridge.friction.FrictionSolver` and
:class:`~puma_sim_bridge.model.PumaModel` chooses its path when it is constructed.
"""

import os
from types import ModuleType
from typing import Optional

__all__ = ['PURE_PYTHON_ENV', 'enabled', 'extension', 'fast3']

PURE_PYTHON_ENV = 'PUMA_SIM_PURE_PYTHON'
"""The environment variable that forces the Python code when set to anything but 0."""

try:
    from puma_sim_bridge import _fast3 as extension
except ImportError:  # the sources without a build (the unit tier)
    extension = None

enabled: bool = extension is not None and os.environ.get(PURE_PYTHON_ENV, '0') in ('', '0')
"""Whether objects constructed from now on take the C path (False: the Python code)."""


def fast3() -> Optional[ModuleType]:
    """Return the extension module if the C path is in use, else ``None``."""
    return extension if enabled and extension is not None else None
