"""
ROS-free control core: reference, signals, the TDE laws, compensators, supervision, baselines.

Imports numpy and :mod:`tde_fuzzy_controller.fuzzy` only; never rclpy, message packages,
PyBullet, matplotlib or rosbags (checked by ``test_layers.py``).
"""

import pkgutil

# Before the imports below (laws imports native, which imports the extension): the built
# _step3 is found in the install beside these sources (see the package's __init__).
__path__ = pkgutil.extend_path(__path__, __name__)

from tde_fuzzy_controller.core.config import ControllerConfig
from tde_fuzzy_controller.core.laws import LawSetup, TdeController
from tde_fuzzy_controller.core.supervisor import Supervisor, SupervisorConfig, Verdict
from tde_fuzzy_controller.core.trajectory import ProfileConfig, QuinticProfile

__all__ = ['ControllerConfig', 'LawSetup', 'ProfileConfig', 'QuinticProfile', 'Supervisor',
           'SupervisorConfig', 'TdeController', 'Verdict']
