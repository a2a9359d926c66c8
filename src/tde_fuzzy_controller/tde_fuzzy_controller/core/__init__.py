"""
ROS-free control core: reference, signals, the TDE laws, compensators, supervision, baselines.

Imports numpy and :mod:`tde_fuzzy_controller.fuzzy` only; never rclpy, message packages,
PyBullet, matplotlib or rosbags (checked by ``test_layers.py``).
"""

from tde_fuzzy_controller.core.config import ControllerConfig
from tde_fuzzy_controller.core.laws import LawSetup, TdeController
from tde_fuzzy_controller.core.supervisor import Supervisor, SupervisorConfig, Verdict
from tde_fuzzy_controller.core.trajectory import ProfileConfig, QuinticProfile

__all__ = ['ControllerConfig', 'LawSetup', 'ProfileConfig', 'QuinticProfile', 'Supervisor',
           'SupervisorConfig', 'TdeController', 'Verdict']
