"""
Model-free TDE control of robot arms in torque mode: the controller alone.

Layers, each importing only the ones above it:

- :mod:`tde_fuzzy_controller.fuzzy`: the Mamdani FIS (numpy);
- :mod:`tde_fuzzy_controller.core`: reference, signals, the laws (:class:`~.core.TdeController`),
  compensators, supervision (:class:`~.core.Supervisor`) and the baselines (numpy);
- :mod:`tde_fuzzy_controller.ros`: parameters and the node
  (:class:`~.ros.controller_node.TdeFuzzyControllerNode`; rclpy and message packages).

The simulator and the experiment tooling are other packages; this one imports neither.
"""

import pkgutil

# The compiled extension (core/native.py) exists only in the colcon install: the package
# tests, which import these sources with the install on sys.path, find it there. The
# sources come first, so nothing else is taken from the install.
__path__ = pkgutil.extend_path(__path__, __name__)
