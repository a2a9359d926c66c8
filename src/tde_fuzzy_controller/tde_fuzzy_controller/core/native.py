"""
The C extension of the control step of up to three joints (``_step3``), or the Python code.

:mod:`tde_fuzzy_controller.core._step3` computes :meth:`.TdeController._step_values` (with
:meth:`.MeasuredSignals.update_values` and :meth:`.BreakawayPull.apply_values`) bit for bit
as the Python float code does, several times faster; the compensator c(s) and the pull's
lift stay numpy and are called back, and a cross-fade after a setup change takes the Python
step. It is built by ``colcon build`` (setup.py); the sources alone, as the unit tier runs
them, have no extension and take the Python code.

``TDE_CONTROLLER_PURE_PYTHON=1`` in the environment at import forces the Python code, and
so does setting :data:`enabled` to ``False`` (the tests compare both paths in one process):
each :class:`~.laws.TdeController` chooses its path when it is constructed.
"""

import os
from types import ModuleType
from typing import Optional

__all__ = ['PURE_PYTHON_ENV', 'enabled', 'extension', 'step3']

PURE_PYTHON_ENV = 'TDE_CONTROLLER_PURE_PYTHON'
"""The environment variable that forces the Python code when set to anything but 0."""

try:
    from tde_fuzzy_controller.core import _step3 as extension
except ImportError:  # the sources without a build (the unit tier)
    extension = None

enabled: bool = extension is not None and os.environ.get(PURE_PYTHON_ENV, '0') in ('', '0')
"""Whether controllers constructed from now on take the C path (False: the Python code)."""


def step3() -> Optional[ModuleType]:
    """Return the extension module if the C path is in use, else ``None``."""
    return extension if enabled and extension is not None else None
