"""
The Mamdani fuzzy system of the TDE-Fuzzy compensator, ROS-free (numpy only).

Modules, in the order they build on each other:

- :mod:`.membership`: triangles and trapezoids;
- :mod:`.errors`: :class:`FisError` (a field path and a reason), :class:`FisFileError`;
- :mod:`.reference`: the FIS's geometry and its slow reference centroids;
- :mod:`.table`: the fast exact piecewise-rational table, and the stability check;
- :mod:`.config`: :class:`FisConfig`, the paper's sets and rules, the structural checks;
- :mod:`.mamdani`: :class:`MamdaniFis`, the evaluator of the control path;
- :mod:`.matlab`: MATLAB ``.fis`` text, read and written.

The names below are the public API; the ROS parameters of a FIS are mapped in
:mod:`tde_fuzzy_controller.ros.fis_parameters`.
"""

from tde_fuzzy_controller.fuzzy.config import (DEFUZZIFIERS, FisConfig, PAPER_INPUT_SETS,
                                               PAPER_OUTPUT_SETS, PAPER_RULES)
from tde_fuzzy_controller.fuzzy.errors import FisError, FisFileError
from tde_fuzzy_controller.fuzzy.mamdani import MamdaniFis
from tde_fuzzy_controller.fuzzy.matlab import read_fis, write_fis
from tde_fuzzy_controller.fuzzy.membership import membership, trapezoid, triangle

__all__ = ['DEFUZZIFIERS', 'PAPER_INPUT_SETS', 'PAPER_OUTPUT_SETS', 'PAPER_RULES', 'FisConfig',
           'FisError', 'FisFileError', 'MamdaniFis', 'membership', 'read_fis', 'trapezoid',
           'triangle', 'write_fis']
