"""
Baseline: computed-torque control with the arm's rigid-body model.

The textbook model-based law::

    tau = M(q) (ddq_d + KD de + KP e) + h(q, dq)

with M the joint-space inertia (links plus reflected rotor inertia) and h gravity plus
Coriolis/centrifugal torque, both evaluated from the arm's URDF by PyBullet's rigid-body
algorithms, for an assumed payload and armature. If the model is exact the closed loop is
the paper's desired error dynamics e'' + KD e' + KP e = 0. It has no friction model, and its
payload and rotor inertias are what the user believes (the datasheet's), not what the robot
has: this is exactly the modelling the TDE laws avoid, and whatever the model misses acts on
the error dynamics as a disturbance M^-1 (tau_friction + model error), reduced only by KP.

As everywhere in the package dq is the backward difference of the measured positions (the
robot measures only positions).
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from typing import Sequence

import numpy as np

from .pid import check_joints, check_vector
from ..signals import ControllerOutputs

__all__ = ['ComputedTorqueConfig', 'ComputedTorqueController']


@dataclass(frozen=True)
class ComputedTorqueConfig:
    """
    Gains, assumed model and limits of the computed-torque controller.

    Attributes
    ----------
    joints : tuple of str
        The arm's three joint names (waist, shoulder, elbow: the URDF's DOF order).
    kp, kd : tuple of float
        Gains of the injected error dynamics e'' + KD e' + KP e = 0 (1/s^2, 1/s); the paper's
        100 and 20 by default. s is computed with them.
    payload_mass : float
        Payload the model assumes at the tool, kg.
    armature : tuple of float
        Reflected rotor inertia the model assumes, kg m^2 (default the simulator's 0.5, 0.5,
        0.25, as if taken from the motor datasheet).
    effort_limits : tuple of float
        Symmetric torque limits, N m; the command is clipped to them.
    gravity : float
        Gravitational acceleration the model assumes, m/s^2.
    urdf_path : str or None
        URDF of the arm; None: the one shipped with puma_sim_bridge.

    """

    joints: tuple[str, ...] = ('waist', 'shoulder', 'elbow')
    kp: tuple[float, ...] = (100.0, 100.0, 100.0)
    kd: tuple[float, ...] = (20.0, 20.0, 20.0)
    payload_mass: float = 3.0
    armature: tuple[float, ...] = (0.5, 0.5, 0.25)
    effort_limits: tuple[float, ...] = (76.0, 76.0, 38.0)
    gravity: float = 9.81
    urdf_path: str | None = None

    @property
    def n(self) -> int:
        """Return the number of joints."""
        return len(self.joints)

    def validate(self) -> None:
        """
        Check every field.

        Raises
        ------
        ValueError
            Naming the first invalid field, e.g.
            ``payload_mass = -1.0: must be a finite number >= 0 kg``.

        """
        n = check_joints(self.joints)
        if n != 3:
            raise ValueError(f'joints: the arm model has 3 joints, got {n}')
        check_vector('kp', self.kp, n)
        check_vector('kd', self.kd, n)
        for name, unit in (('payload_mass', 'kg'), ('gravity', 'm/s^2')):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) \
                    or not math.isfinite(value) or value < 0.0:
                raise ValueError(f'{name} = {value!r}: must be a finite number >= 0 {unit}')
        check_vector('armature', self.armature, n)
        check_vector('effort_limits', self.effort_limits, n, strict=True)
        if self.urdf_path is not None and not isinstance(self.urdf_path, str):
            raise ValueError(f'urdf_path = {self.urdf_path!r}: must be a path or None')


class _CtcSetup:
    """The model and arrays a computed-torque step reads, built from a validated config."""

    _MODEL_FIELDS = ('payload_mass', 'armature', 'gravity', 'urdf_path')

    def __init__(self, config: ComputedTorqueConfig, reuse: '_CtcSetup | None' = None):
        config.validate()
        self.config = config
        self.kp = np.array(config.kp, dtype=float)
        self.kd = np.array(config.kd, dtype=float)
        self.limits = np.array(config.effort_limits, dtype=float)
        self.neg_limits = -self.limits
        if reuse is not None and all(
                getattr(reuse.config, f) == getattr(config, f) for f in self._MODEL_FIELDS):
            self.model = reuse.model
            return
        # Lazily: only this baseline needs PyBullet; the rest of the package does not.
        from puma_sim_bridge.model import PumaModel, RobotParams
        params = RobotParams(payload_mass=float(config.payload_mass),
                             armature=tuple(config.armature), gravity=float(config.gravity),
                             friction_enabled=False)
        self.model = PumaModel(params, urdf_path=config.urdf_path)

    def close(self) -> None:
        """Release the model's PyBullet client."""
        self.model.close()


class ComputedTorqueController(ControllerOutputs):
    """
    BASELINE: computed torque with the URDF model, with the interface of ``TdeController``.

    Needs PyBullet (through ``puma_sim_bridge.model``, imported when the controller is
    built) and a private PyBullet client for the model; ``close()`` releases it.

    After each ``step`` these attributes hold one value per joint (arrays overwritten in
    place):

    - ``e``, ``de``, ``dq``, ``ddq_prev``, ``s``: as in ``TdeController`` (``dq`` from the
      positions; ``ddq_prev`` by eq. (18), reported, not used; ``s`` with ``kp``/``kd``);
    - ``tde`` (N m): h(q, dq), the model's gravity + Coriolis torque: the part that the TDE
      estimates, here computed from the model;
    - ``injection`` (N m): M(q) (ddq_d + KD de + KP e);
    - ``compensator`` (N m): 0 (no friction compensation: the model has no friction);
    - ``effort_unsaturated``, ``effort`` (N m), ``saturated`` (bool);
    - ``mass_matrix`` (3 x 3, kg m^2): M(q) of the step.

    ``tau0`` of ``reset`` is accepted for the common interface and ignored: the model gives
    the holding torque h(q0, 0) itself.
    """

    def __init__(self, config: ComputedTorqueConfig | None = None):
        self._setup = _CtcSetup(ComputedTorqueConfig() if config is None else config)
        self._retired: list[_CtcSetup] = []
        n = self._setup.config.n
        ControllerOutputs.__init__(self, n)
        self._u = np.zeros(n)
        self.mass_matrix = np.zeros((n, n))

    @property
    def config(self) -> ComputedTorqueConfig:
        """Return the configuration in use."""
        return self._setup.config

    def configure(self, config: ComputedTorqueConfig) -> None:
        """
        Validate ``config`` and use it from the next step on (ValueError if invalid).

        A new model is built only when the assumed payload, armature, gravity or URDF
        change (a few ms, off the control path); the replaced one is released at the next
        ``configure`` or at ``close``, when no step can still be using it.
        """
        for old in self._retired:
            old.close()
        self._retired.clear()
        current = self._setup
        setup = _CtcSetup(config, reuse=current)
        self._setup = setup
        if setup.model is not current.model:
            self._retired.append(current)

    def reset(self, q0: Sequence[float], tau0: Sequence[float] | None = None,
              dq0: Sequence[float] | None = None, period: float = 0.0) -> None:
        """Activate at ``q0`` (rad), moving at ``dq0`` if given; ``tau0`` is ignored."""
        self._signals.reset(q0, dq0, period)

    def step(self, q: np.ndarray, dt: float, q_d: np.ndarray, dq_d: np.ndarray,
             ddq_d: np.ndarray) -> np.ndarray:
        """
        Compute the torque for the sample ``q`` (rad) taken ``dt`` > 0 s after the last one.

        ``q_d``, ``dq_d``, ``ddq_d`` are the reference at this sample. Returns ``effort``
        (N m, clipped to the limits); the array is owned by the controller.
        """
        setup = self._setup  # read once: the whole step uses one consistent setup
        sig = self._signals
        sig.update(q, dt, q_d, dq_d, setup.kp, setup.kd)
        np.multiply(setup.kd, sig.de, out=self._u)
        self._u += setup.kp * sig.e
        self._u += ddq_d
        model = setup.model
        self.mass_matrix[:] = model.mass_matrix(q)
        self.tde[:] = model.bias_torque(q, sig.dq)
        np.dot(self.mass_matrix, self._u, out=self.injection)
        np.add(self.injection, self.tde, out=self.effort_unsaturated)
        np.clip(self.effort_unsaturated, setup.neg_limits, setup.limits, out=self.effort)
        np.not_equal(self.effort, self.effort_unsaturated, out=self.saturated)
        return self.effort

    def close(self) -> None:
        """Release the model's PyBullet client (idempotent)."""
        for old in self._retired:
            old.close()
        self._retired.clear()
        self._setup.close()

    def __enter__(self) -> 'ComputedTorqueController':
        """Return self (context-manager support)."""
        return self

    def __exit__(self, *exc_info: object) -> None:
        """Close the model."""
        self.close()
