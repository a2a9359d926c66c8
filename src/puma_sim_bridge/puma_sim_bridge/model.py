"""
PyBullet model of a 3-DOF PUMA-type arm standing in for the Samsung Faraman AT2.

No ROS in here: this module only needs ``pybullet`` and ``numpy``.

The robot
---------
Three revolute joints ``waist`` (vertical axis), ``shoulder`` and ``elbow`` (parallel
horizontal axes) and a payload rigidly fixed at the forearm tip (see ``urdf/puma_at2.urdf``
for the full parameter list):

=========  ========  ===================================  ==========================
link       mass, kg  COM in link frame, m                 inertia about COM, kg m^2
=========  ========  ===================================  ==========================
turret     5.0       (0, 0, 0.125)                        (0.03404, 0.03404, 0.016)
upper_arm  4.0       (0.125, 0, 0), length 0.25           (0.0032, 0.02243, 0.02243)
forearm    2.0       (0.125, 0, 0), length 0.25           (0.0009, 0.01087, 0.01087)
payload    3.0 *     at the forearm tip                   0.001 * mass on each axis
=========  ========  ===================================  ==========================

(*) default, settable at run time (0 allowed).  The shoulder is 0.25 m above the waist joint
and offset 0.10 m sideways.  At ``q = 0`` the arm is stretched horizontally; positive
shoulder/elbow angles lift it.  Gravity is ``-gravity`` along z, the base is fixed.

The reflected rotor inertia (armature, ``Jm * N**2`` at the joint) is *not* in the URDF: it
is added per joint as described below.  With the default armature (0.5, 0.5, 0.25) kg m^2
the TDC stability measure ``||I - M(q)^-1 diag(0.789, 0.713, 0.357)||_2`` stays within about
0.24..0.47 (payload 0 kg) and 0.26..0.74 (payload 3 kg) over the shoulder/elbow workspace
(it does not depend on the waist angle).

One substep (``PumaModel.step``)
--------------------------------
With ``q, qd`` the state at the start of the substep, ``dt = params.substep``:

1. ``tau`` is clipped to ``params.effort_limits``.
2. ``M = M_links(q) + diag(armature)`` (PyBullet ``calculateMassMatrix``) and
   ``h = h(q, qd)`` (gravity + Coriolis/centrifugal, ``calculateInverseDynamics`` with zero
   acceleration).
3. Viscous friction ``-viscous * qd`` is explicit.  The friction-free end-of-substep
   velocity is ``v_free = qd + dt * M^-1 (tau - viscous * qd - h)``.
4. Coulomb + Stribeck + stiction friction and the joint-limit stops are solved implicitly
   at the velocity level (``friction.FrictionSolver``) with the same ``M``, so that the
   end-of-substep velocity is ``v_free + dt * M^-1 (f + l)`` with the friction law holding
   at that velocity.
5. The armature model ``M q'' = tau_net - h`` is realised exactly in PyBullet, which has no
   rotor inertia, by applying ``tau_net - armature * q''`` with
   ``q'' = M^-1 (tau_net - h)``, ``tau_net = tau - viscous * qd + f + l``.  PyBullet's
   semi-implicit Euler then gives ``qd' = qd + dt * q''`` and ``q' = q + dt * qd'``: exactly
   the velocity the friction solve assumed.

The actuator (``RobotParams`` ``current_loop_bandwidth`` ... ``noise_seed``; all off by
default, and then none of the following runs: the substep above is the model, bit for bit)
-----------------------------------------------------------------------------------------
* The command, clipped, passes :class:`~puma_sim_bridge.actuator.Actuator` each substep:
  transport delay, current-loop lag, torque ripple, torque noise; the result is the motor
  torque (:meth:`PumaModel.actuator_torque`; :meth:`PumaModel.applied_torque` stays the
  clipped command).
* Compliant joints (``joint_stiffness`` > 0): each joint is a two-mass system. The rotor, of
  inertia ``armature``, at angle ``theta`` (the joint's scale, over the gear ratio), takes
  the motor torque, the friction (viscous explicit, Coulomb/Stribeck/stiction implicit, as
  above, with the rotor's own inertia) and the transmission's torque
  ``-(k (theta - q) + d (theta' - q'))``; the links, PyBullet's rigid body without the
  armature, take that transmission torque, gravity and Coriolis, and the stops. Friction
  acts on the rotor because in a geared (harmonic-drive) joint it arises in the motor's and
  the wave generator's bearings and in the tooth mesh, on the input side of the flexspline,
  which is the spring (Taghirad and Belanger 1998; the output bearing's share is neglected).
  Symplectic Euler like PyBullet's step: the spring at the start of the substep, then both
  velocities, then both positions; the stiffness must let the substep integrate it (the
  highest natural frequency w with w dt <= 1, checked at every reset and payload change).
  A reset puts both sides at rest in static balance (``k (theta - q) = g(q)``).
* The encoder reads ``theta`` (``encoder_side: motor``, the AT2's) or ``q`` (``link``), plus
  Gaussian noise before the quantization (``encoder_noise``), one reading per state.

PyBullet details handled here: the default velocity motors are disabled, a
``TORQUE_CONTROL`` command is sent before every ``stepSimulation``, link and joint damping
are 0, sleeping is disabled, PyBullet's own URDF joint-limit constraints are moved out of
the way (limits are enforced by step 4), and the PyBullet world is rebuilt whenever the
payload mass changes (PyBullet caches the inverse-dynamics tree used by
``calculateMassMatrix``/``calculateInverseDynamics`` and does not update it after
``changeDynamics``).  PyBullet clamps joint speeds at 100 rad/s, far above anything this
arm reaches under its effort limits.

The three-joint substep (rigid joints) and the three-joint friction solve run in C when the
package's extension is built (:mod:`puma_sim_bridge.native`): the same PyBullet calls and
the same arithmetic, bit for bit; the Python code here is the reference and the fallback.
"""

import contextlib
import ctypes
from dataclasses import dataclass
import math
import os
from pathlib import Path
import sys
from typing import Iterator, List, NoReturn, Optional, Sequence, Tuple, Union

import numpy as np


_LIBC = ctypes.CDLL(None)


@contextlib.contextmanager
def _quiet_stdout() -> Iterator[None]:
    """Silence C-level writes to stdout (PyBullet's build-time and argv banners)."""
    try:
        sys.stdout.flush()
        saved = os.dup(1)
    except (OSError, ValueError):  # no usable stdout: nothing to silence
        yield
        return
    try:
        with open(os.devnull, 'w') as devnull:
            os.dup2(devnull.fileno(), 1)
            yield
    finally:
        _LIBC.fflush(None)  # C stdio buffers what it printed; drop it into /dev/null now
        os.dup2(saved, 1)
        os.close(saved)


with _quiet_stdout():
    import pybullet
    from pybullet_utils.bullet_client import BulletClient

from puma_sim_bridge import native  # noqa: E402 (after the quiet import)
from puma_sim_bridge.actuator import Actuator  # noqa: E402
from puma_sim_bridge.friction import FrictionSolver  # noqa: E402

__all__ = ['DEFAULT_URDF_PATH', 'JOINT_NAMES', 'PumaModel', 'RobotParams']

JOINT_NAMES: Tuple[str, ...] = ('waist', 'shoulder', 'elbow')
"""Joint names, in DOF order; the same names as the URDF joints."""

PAYLOAD_LINK_NAME = 'payload'

DEFAULT_URDF_PATH: Path = Path(__file__).parent / 'urdf' / 'puma_at2.urdf'
"""The AT2 stand-in URDF shipped inside the package."""

# PyBullet's URDF joint limits are replaced by these (never reached), see _build().
_PYBULLET_LIMIT = 1.0e6
# Payload inertia per kg when the URDF payload has no mass to scale from (solid sphere of
# radius 0.05 m: 2/5 r^2), kg m^2 per kg.
_PAYLOAD_INERTIA_PER_KG = 0.001

_DEG = math.pi / 180.0
# The rotor of a two-mass joint has no stops: its velocity bounds, for the 3-joint solver.
_UNBOUNDED3 = ((-math.inf,) * 3, (math.inf,) * 3)


@dataclass(frozen=True)
class RobotParams:
    """
    Physical and numerical parameters of the simulated arm.

    Per-joint tuples have one value per joint, in the robot's joint order; the defaults are
    the AT2's (waist, shoulder, elbow), and :mod:`puma_sim_bridge.robots` builds the
    parameters of the other robots from their robot YAML.  Construction validates the
    values (see :meth:`validate`) and stores sequences as tuples of float.

    Attributes
    ----------
    substep : float
        Physics step, s.
    gravity : float
        Magnitude of the gravitational acceleration (acting along -z), m/s^2.
    payload_mass : float
        Initial payload mass at the forearm tip, kg (>= 0).
    armature : tuple of float
        Reflected rotor inertia ``Jm * N**2`` at the joint (link side), kg m^2 (> 0: a
        geared joint always has one).
    viscous : tuple of float
        Viscous friction coefficient, N m s/rad (always active).
    coulomb : tuple of float
        Coulomb (kinetic) friction level, N m.
    stiction : tuple of float
        Stiction (breakaway) level, N m, ``>= coulomb``.
    stribeck_velocity : float or tuple of float
        Stribeck velocity, rad/s: one value for every joint, or one per joint.
    friction_enabled : bool
        ``False`` removes Coulomb/stiction/Stribeck friction (viscous stays).
    effort_limits : tuple of float
        Commanded joint torques are clipped to ``[-limit, limit]``, N m.
    encoder_resolution : float
        Joint angle per encoder count, rad (AT2: 8192 pulses/rev at the motor, 120:1 gear).
    position_lower, position_upper : tuple of float
        Joint position limits, rad (inelastic stops).
    current_loop_bandwidth : float
        Bandwidth of the amplifiers' current loop as a first-order lag, Hz; 0: an ideal
        torque source (the default).
    transport_delay : float
        Time from the command to the amplifier, s: a whole number of substeps (0: none).
    joint_stiffness : tuple of float
        Torsional stiffness of each joint's transmission, N m/rad, one value for every joint
        or one per joint: 0 on every joint (the default) is the rigid joint; > 0 on every
        joint makes each a two-mass system, the rotor (``armature``) on the motor side, the
        links (the rigid-body model) on the link side, with friction on the motor side.
    joint_damping : tuple of float
        Damping of the transmission, N m s/rad, beside ``joint_stiffness`` (same layout).
    encoder_side : str
        ``motor`` (the AT2's encoder, on the motor shaft) or ``link``: which side of a
        compliant joint the encoder measures (the same for a rigid one).
    torque_noise : tuple of float
        Standard deviation of white torque noise per substep, N m (one or one per joint).
    torque_ripple : tuple of float
        Amplitude of the torque ripple ``A sin(c theta_motor)``, N m (one or one per joint).
    torque_ripple_cycles : tuple of float
        Ripple cycles ``c`` per joint revolution (one or one per joint); > 0 where
        ``torque_ripple`` is.
    encoder_noise : float
        Standard deviation of the noise added to the encoder's angle before it is
        quantized, rad; 0: none.
    noise_seed : int
        Seed of the torque and encoder noise (separate streams); a reset restarts them.

    """

    substep: float = 0.0005
    gravity: float = 9.81
    payload_mass: float = 3.0
    armature: Tuple[float, ...] = (0.5, 0.5, 0.25)
    viscous: Tuple[float, ...] = (3.0, 3.0, 1.5)
    coulomb: Tuple[float, ...] = (6.0, 6.0, 3.0)
    stiction: Tuple[float, ...] = (7.5, 7.5, 3.75)
    stribeck_velocity: Union[float, Tuple[float, ...]] = 0.01
    friction_enabled: bool = True
    effort_limits: Tuple[float, ...] = (76.0, 76.0, 38.0)
    encoder_resolution: float = 2.0 * math.pi / (8192 * 120)
    position_lower: Tuple[float, ...] = (-170.0 * _DEG, -135.0 * _DEG, -150.0 * _DEG)
    position_upper: Tuple[float, ...] = (170.0 * _DEG, 135.0 * _DEG, 150.0 * _DEG)
    # The actuator (README, The actuator): every option off by default, so that the model
    # is the rigid, ideal-torque one bit for bit.
    current_loop_bandwidth: float = 0.0
    transport_delay: float = 0.0
    joint_stiffness: Tuple[float, ...] = (0.0,)
    joint_damping: Tuple[float, ...] = (0.0,)
    encoder_side: str = 'motor'
    torque_noise: Tuple[float, ...] = (0.0,)
    torque_ripple: Tuple[float, ...] = (0.0,)
    torque_ripple_cycles: Tuple[float, ...] = (0.0,)
    encoder_noise: float = 0.0
    noise_seed: int = 0

    _VECTOR_FIELDS = ('armature', 'viscous', 'coulomb', 'stiction', 'effort_limits',
                      'position_lower', 'position_upper')
    #: Per-joint actuator fields: one value for every joint, or one per joint.
    _ACTUATOR_VECTORS = ('joint_stiffness', 'joint_damping', 'torque_noise', 'torque_ripple',
                         'torque_ripple_cycles')
    #: The actuator's fields, all of them (the simulator's parameters of the same names).
    ACTUATOR_FIELDS = ('current_loop_bandwidth', 'transport_delay', 'joint_stiffness',
                       'joint_damping', 'encoder_side', 'torque_noise', 'torque_ripple',
                       'torque_ripple_cycles', 'encoder_noise', 'noise_seed')

    def __post_init__(self) -> None:
        """Validate and store the per-joint sequences as tuples of float."""
        self.validate()
        for name in self._VECTOR_FIELDS + self._ACTUATOR_VECTORS:
            object.__setattr__(self, name, tuple(float(x) for x in getattr(self, name)))
        object.__setattr__(self, 'noise_seed', int(self.noise_seed))
        if not isinstance(self.stribeck_velocity, (int, float)):
            object.__setattr__(self, 'stribeck_velocity',
                               tuple(float(x) for x in self.stribeck_velocity))

    @property
    def n(self) -> int:
        """Return the number of joints."""
        return len(self.armature)

    def per_joint(self, name: str) -> Tuple[float, ...]:
        """Return the per-joint actuator field ``name`` with one value per joint."""
        values = getattr(self, name)
        return tuple(values) * self.n if len(values) == 1 else tuple(values)

    @property
    def compliant(self) -> bool:
        """Return whether the joints are two-mass systems (joint_stiffness > 0)."""
        return any(x > 0.0 for x in self.joint_stiffness)

    @property
    def delay_substeps(self) -> int:
        """Return the transport delay as a number of substeps."""
        return int(round(self.transport_delay / self.substep))

    @property
    def actuated(self) -> bool:
        """Return whether the torque path has a delay, a lag, ripple or noise."""
        return (self.current_loop_bandwidth > 0.0 or self.delay_substeps > 0 or
                any(x > 0.0 for x in self.torque_noise + self.torque_ripple))

    def validate(self) -> None:
        """
        Check all fields.

        Raises
        ------
        ValueError
            If a field is malformed; the message starts with ``RobotParams.<field>``
            and says why.

        """
        n = len(self.armature) if isinstance(self.armature, (tuple, list, np.ndarray)) \
            else 0

        def fail(name: str, why: str) -> NoReturn:
            raise ValueError(f'RobotParams.{name}: {why}, got {getattr(self, name)!r}')

        def scalar(name: str, positive: bool) -> float:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
                fail(name, 'must be a number')
            value = float(value)
            if not math.isfinite(value):
                fail(name, 'must be finite')
            if positive and not value > 0.0:
                fail(name, 'must be > 0')
            if not positive and value < 0.0:
                fail(name, 'must be >= 0')
            return value

        def vector(name: str, positive: Optional[bool]) -> Tuple[float, ...]:
            value = getattr(self, name)
            if isinstance(value, (str, bytes)):
                fail(name, 'must be a sequence of numbers, one per joint')
            try:
                out = tuple(float(x) for x in value)
            except (TypeError, ValueError):
                fail(name, 'must be a sequence of numbers, one per joint')
            if len(out) != n or n == 0:
                fail(name, f'must have one value per joint ({n}, as armature), '
                     f'not {len(out)}')
            if not all(math.isfinite(x) for x in out):
                fail(name, 'must be finite')
            if positive is True and not all(x > 0.0 for x in out):
                fail(name, 'must be > 0')
            if positive is False and not all(x >= 0.0 for x in out):
                fail(name, 'must be >= 0')
            return out

        scalar('substep', positive=True)
        scalar('gravity', positive=False)
        scalar('payload_mass', positive=False)
        if n == 0:
            fail('armature', 'must be a non-empty sequence of numbers, one per joint')
        vector('armature', positive=True)
        vector('viscous', positive=False)
        coulomb = vector('coulomb', positive=False)
        stiction = vector('stiction', positive=False)
        if any(s < c for s, c in zip(stiction, coulomb)):
            fail('stiction', f'must be >= coulomb {coulomb} on every joint')
        if isinstance(self.stribeck_velocity, (tuple, list, np.ndarray)):
            vector('stribeck_velocity', positive=True)
        else:
            scalar('stribeck_velocity', positive=True)
        if not isinstance(self.friction_enabled, (bool, np.bool_)):
            fail('friction_enabled', 'must be a bool')
        vector('effort_limits', positive=True)
        scalar('encoder_resolution', positive=True)
        lower = vector('position_lower', positive=None)
        upper = vector('position_upper', positive=None)
        if not all(lo < up for lo, up in zip(lower, upper)):
            fail('position_upper', f'must be > position_lower {lower} on every joint')
        self._validate_actuator(n, fail, scalar)

    def _validate_actuator(self, n: int, fail, scalar) -> None:
        """Check the actuator's fields (see the class documentation)."""
        def per_joint(name: str) -> Tuple[float, ...]:
            value = getattr(self, name)
            if isinstance(value, (str, bytes)) or not isinstance(
                    value, (tuple, list, np.ndarray)):
                fail(name, 'must be a sequence of numbers: one for every joint, or one per '
                     'joint')
            try:
                out = tuple(float(x) for x in value)
            except (TypeError, ValueError):
                fail(name, 'must be a sequence of numbers')
            if len(out) not in (1, n):
                fail(name, f'must have one value (every joint) or one per joint ({n}), '
                     f'not {len(out)}')
            if not all(math.isfinite(x) for x in out):
                fail(name, 'must be finite')
            if not all(x >= 0.0 for x in out):
                fail(name, 'must be >= 0')
            return out * n if len(out) == 1 else out

        scalar('current_loop_bandwidth', positive=False)
        delay = scalar('transport_delay', positive=False)
        substeps = delay / float(self.substep)
        if abs(substeps - round(substeps)) > 1e-9 * max(1.0, substeps):
            fail('transport_delay', f'must be a whole number of substeps of {self.substep} s '
                 f'(it is {substeps:.6g} substeps)')
        stiffness = per_joint('joint_stiffness')
        damping = per_joint('joint_damping')
        if any(k > 0.0 for k in stiffness) and not all(k > 0.0 for k in stiffness):
            fail('joint_stiffness', 'must be 0 on every joint (rigid joints) or > 0 on every '
                 'joint (two-mass joints): a mix is not modelled')
        if any(d > 0.0 for d in damping) and not any(k > 0.0 for k in stiffness):
            fail('joint_damping', 'needs joint_stiffness > 0: a rigid joint has no '
                 'transmission to damp')
        if self.encoder_side not in ('motor', 'link'):
            fail('encoder_side', "must be 'motor' or 'link'")
        per_joint('torque_noise')
        ripple = per_joint('torque_ripple')
        cycles = per_joint('torque_ripple_cycles')
        if any(a > 0.0 and not c > 0.0 for a, c in zip(ripple, cycles)):
            fail('torque_ripple_cycles', f'must be > 0 where torque_ripple {ripple} is > 0')
        scalar('encoder_noise', positive=False)
        seed = self.noise_seed
        if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or \
                seed < 0:
            fail('noise_seed', 'must be an integer >= 0')


def _inverse_sym3(a00: float, a01: float, a02: float, a11: float, a12: float,
                  a22: float) -> Tuple[float, float, float, float, float, float]:
    """Return the upper triangle of the inverse of a symmetric 3x3 matrix, by cofactors."""
    # Plain floats: numpy on 3x3 costs several times more per physics substep.
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    inv_det = 1.0 / (a00 * c00 + a01 * c01 + a02 * c02)
    return (c00 * inv_det, c01 * inv_det, c02 * inv_det, (a00 * a22 - a02 * a02) * inv_det,
            (a01 * a02 - a00 * a12) * inv_det, (a00 * a11 - a01 * a01) * inv_det)


def _spectral_norm3(e: Sequence[Sequence[float]]) -> float:
    """
    Return the largest singular value of a 3x3 matrix, in closed form.

    The largest eigenvalue of the symmetric E^T E by the trigonometric solution of its
    characteristic cubic (Smith, 1961): ~3 us against ~25 us for numpy's SVD on a 3x3, which
    matters at 500 Hz.
    """
    (e00, e01, e02), (e10, e11, e12), (e20, e21, e22) = e
    b00 = e00 * e00 + e10 * e10 + e20 * e20
    b11 = e01 * e01 + e11 * e11 + e21 * e21
    b22 = e02 * e02 + e12 * e12 + e22 * e22
    b01 = e00 * e01 + e10 * e11 + e20 * e21
    b02 = e00 * e02 + e10 * e12 + e20 * e22
    b12 = e01 * e02 + e11 * e12 + e21 * e22
    q = (b00 + b11 + b22) / 3.0
    off = b01 * b01 + b02 * b02 + b12 * b12
    p2 = (b00 - q) ** 2 + (b11 - q) ** 2 + (b22 - q) ** 2 + 2.0 * off
    if p2 <= 1e-300:
        return math.sqrt(max(q, 0.0))  # a multiple of the identity
    p = math.sqrt(p2 / 6.0)
    c00, c11, c22 = (b00 - q) / p, (b11 - q) / p, (b22 - q) / p
    c01, c02, c12 = b01 / p, b02 / p, b12 / p
    det = (c00 * (c11 * c22 - c12 * c12) - c01 * (c01 * c22 - c12 * c02) +
           c02 * (c01 * c12 - c11 * c02))
    r = min(max(det / 2.0, -1.0), 1.0)
    lam = q + 2.0 * p * math.cos(math.acos(r) / 3.0)
    return math.sqrt(max(lam, 0.0))


def params_initial(n: int, lower: Sequence[float], upper: Sequence[float]) -> List[float]:
    """Return the default initial position: zero, or the nearest limit (Panda's elbow)."""
    return [min(max(0.0, lo), up) for lo, up in zip(lower, upper)][:n]


def _vector(name: str, values: Sequence[float], n: int) -> List[float]:
    try:
        out = [float(x) for x in values]
    except TypeError as exc:
        raise ValueError(f'{name}: expected {n} numbers, got {values!r}') from exc
    if len(out) != n or not all(math.isfinite(x) for x in out):
        raise ValueError(f'{name}: expected {n} finite numbers, got {values!r}')
    return out


class PumaModel:
    """
    The simulated AT2 stand-in: true state, torque input, quantized position output.

    Each instance owns a private PyBullet ``DIRECT`` client, so several models in one
    process do not interfere.

    Parameters
    ----------
    params : RobotParams, optional
        Physical and numerical parameters.
    urdf_path : str, optional
        URDF to load instead of :data:`DEFAULT_URDF_PATH`.  Its movable joints must be
        revolute and exactly ``joint_names``, in this order, and it needs a link
        ``payload_link``.
    joint_names : sequence of str, optional
        The robot's joints, default the AT2's ``waist``, ``shoulder``, ``elbow``; ``params``
        has one value per joint.
    payload_link : str, optional
        The link whose mass is the payload (its URDF inertia is scaled with the mass).

    Notes
    -----
    Units: rad, rad/s, rad/s^2, N m, kg, kg m^2, s.  Joint order everywhere is
    :attr:`joint_names`.

    """

    def __init__(self, params: RobotParams = RobotParams(),
                 urdf_path: Optional[str] = None, *,
                 joint_names: Sequence[str] = JOINT_NAMES,
                 payload_link: str = PAYLOAD_LINK_NAME) -> None:
        params.validate()
        self._params = params
        path = Path(urdf_path) if urdf_path is not None else DEFAULT_URDF_PATH
        if not path.is_file():
            raise FileNotFoundError(f'URDF not found: {path}')
        self._urdf_path = str(path)
        self.joint_names: Tuple[str, ...] = tuple(str(x) for x in joint_names)
        self._n = n = len(self.joint_names)
        if params.n != n:
            raise ValueError(f'RobotParams has {params.n} joints, the robot {n} '
                             f'{self.joint_names}')
        self._payload_link_name = str(payload_link)
        self._zeros = [0.0] * n
        self._dt = float(params.substep)
        self._armature = tuple(float(x) for x in params.armature)
        self._viscous = tuple(float(x) for x in params.viscous)
        self._effort = tuple(float(x) for x in params.effort_limits)
        self._lower = tuple(float(x) for x in params.position_lower)
        self._upper = tuple(float(x) for x in params.position_upper)
        self._resolution = float(params.encoder_resolution)
        self._armature_array = np.array(self._armature)
        self._viscous_array = np.array(self._viscous)
        self._lower_array = np.array(self._lower)
        self._upper_array = np.array(self._upper)
        self._solver = FrictionSolver(params.coulomb, params.stiction,
                                      params.stribeck_velocity,
                                      enabled=bool(params.friction_enabled))
        self._solve3 = self._solver.solve3
        self._closed = False
        with _quiet_stdout():
            self._client = BulletClient(connection_mode=pybullet.DIRECT)
        self._payload_mass = float(params.payload_mass)
        self._q = [0.0] * n
        self._qd = [0.0] * n
        self._steps = 0
        self._last_tau = (0.0,) * n
        self._last_friction = (0.0,) * n
        self._last_limit = (0.0,) * n
        self._setup_actuator(params)
        self.reset(params_initial(n, self._lower, self._upper))

    def _setup_actuator(self, params: RobotParams) -> None:
        """Choose the substep: the rigid, ideal one unless an actuator option is on."""
        n = self._n
        self._compliant = params.compliant
        # Three joints take the unrolled plain-float paths (the AT2's hot path).
        if self._compliant:
            self._stiffness = params.per_joint('joint_stiffness')
            self._damping = params.per_joint('joint_damping')
            # The motor side is decoupled joint by joint: its inverse inertia is diagonal.
            self._motor_minv = [[1.0 / self._armature[i] if i == j else 0.0
                                 for j in range(n)] for i in range(n)]
            # The link side has no friction of its own (README, The actuator), only the
            # stops: the same implicit solver with friction off.
            self._limit_solver = FrictionSolver((0.0,) * n, (0.0,) * n, 1.0, enabled=False)
            self._stiffness_array = np.array(self._stiffness)
            self._damping_array = np.array(self._damping)
            dynamics = self._compliant3 if n == 3 else self._compliant_n
        else:
            dynamics = self._substep3 if n == 3 else self._substep_n
        # The C twin of _substep3 (native.py) when the solver took the C path: bound to the
        # PyBullet world by _build.
        self._native = None
        if not self._compliant and n == 3 and self._solver.native is not None:
            self._native = native.fast3().Rigid3(self._solver.native, self._dt, self._armature,
                                                 self._viscous, self._lower, self._upper)
            self._native_step = self._native.step
            dynamics = self._substep3_native
        self._theta = [0.0] * n
        self._theta_d = [0.0] * n
        self._actuator = None
        if params.actuated:
            self._actuator = Actuator(n, self._dt, params.current_loop_bandwidth,
                                      params.delay_substeps, params.per_joint('torque_noise'),
                                      params.per_joint('torque_ripple'),
                                      params.per_joint('torque_ripple_cycles'),
                                      params.noise_seed)
            self._dynamics = dynamics
            self._substep = self._substep_actuated
        else:
            self._substep = dynamics
        self._last_motor_torque = (0.0,) * n
        # The encoder reads the rotor on the motor side of a compliant joint (the AT2's).
        self._encoder_on_motor = self._compliant and params.encoder_side == 'motor'
        self._encoder_noise = float(params.encoder_noise)
        self._exact_encoder = not self._encoder_on_motor and self._encoder_noise == 0.0
        self._reading = None

    # ----------------------------------------------------------------------------------
    # set-up

    def _build(self, payload_mass: float) -> None:
        """(Re)create the PyBullet world with the given payload mass, state q = qd = 0."""
        c = self._client
        c.resetSimulation()
        c.setGravity(0.0, 0.0, -float(self._params.gravity))
        c.setPhysicsEngineParameter(fixedTimeStep=self._dt, numSubSteps=0)
        body = c.loadURDF(self._urdf_path, useFixedBase=True,
                          flags=pybullet.URDF_USE_INERTIA_FROM_FILE)
        by_name = {}
        payload = None
        movable = []
        for j in range(c.getNumJoints(body)):
            info = c.getJointInfo(body, j)
            name = info[1].decode()
            by_name[name] = (j, info[2])
            if info[2] != pybullet.JOINT_FIXED:
                movable.append(name)
            if info[12].decode() == self._payload_link_name:
                payload = j
        names = self.joint_names
        for name in names:
            if name not in by_name or by_name[name][1] != pybullet.JOINT_REVOLUTE:
                raise ValueError(f'{self._urdf_path}: needs a revolute joint {name!r}')
        if sorted(movable) == sorted(names) and tuple(movable) != names:
            raise ValueError(f'{self._urdf_path}: the joints {names} are not in the order '
                             f'of the URDF\'s chain; list them base to tip, as PyBullet numbers '
                             f'them: {tuple(movable)}')
        if tuple(movable) != names:
            raise ValueError(f'{self._urdf_path}: movable joints must be exactly '
                             f'{names} in this order, found {tuple(movable)}')
        if payload is None:
            raise ValueError(f'{self._urdf_path}: needs a link '
                             f'{self._payload_link_name!r}')
        indices = [by_name[name][0] for name in names]
        for name, j in zip(names, indices):
            # A moving link without mass or inertia makes M(q) singular at some q.
            info = c.getDynamicsInfo(body, j)
            if not (info[0] > 0.0 and all(x > 0.0 for x in info[2])):
                raise ValueError(f'{self._urdf_path}: the link moved by {name!r} needs a '
                                 f'positive mass and inertia, got mass {info[0]}, '
                                 f'principal inertia {tuple(info[2])}')

        # The payload mass must be set before the first calculateMassMatrix /
        # calculateInverseDynamics call: PyBullet builds and caches its inverse-dynamics
        # tree then and never updates it after changeDynamics.
        info = c.getDynamicsInfo(body, payload)
        urdf_mass, urdf_inertia = float(info[0]), tuple(info[2])
        if urdf_mass > 0.0:
            inertia = [x * payload_mass / urdf_mass for x in urdf_inertia]
        else:
            inertia = [_PAYLOAD_INERTIA_PER_KG * payload_mass] * 3
        c.changeDynamics(body, payload, mass=payload_mass, localInertiaDiagonal=inertia)

        c.changeDynamics(body, -1, linearDamping=0.0, angularDamping=0.0,
                         activationState=pybullet.ACTIVATION_STATE_DISABLE_SLEEPING)
        for j in range(c.getNumJoints(body)):
            c.changeDynamics(body, j, linearDamping=0.0, angularDamping=0.0,
                             jointDamping=0.0)
        for j in indices:
            # Separate call: combined with other arguments the limits can be ignored.
            c.changeDynamics(body, j, jointLowerLimit=-_PYBULLET_LIMIT,
                             jointUpperLimit=_PYBULLET_LIMIT)
        c.setJointMotorControlArray(body, indices, pybullet.VELOCITY_CONTROL,
                                    forces=[0.0] * len(indices))
        self._body = body
        self._indices = indices
        self._payload_link = payload
        self._payload_mass = float(payload_mass)
        # Bound PyBullet calls for the hot path (BulletClient builds a partial per lookup).
        self._pb_mass_matrix = c.calculateMassMatrix
        self._pb_inverse_dynamics = c.calculateInverseDynamics
        self._pb_motor = c.setJointMotorControlArray
        self._pb_step = c.stepSimulation
        self._pb_states = c.getJointStates
        if self._native is not None:
            self._native.bind(self._pb_mass_matrix, self._pb_inverse_dynamics, self._pb_motor,
                              self._pb_step, self._pb_states, body, indices,
                              pybullet.TORQUE_CONTROL)

    def _set_state(self, q: Sequence[float], qd: Sequence[float]) -> None:
        c = self._client
        for k, j in enumerate(self._indices):
            c.resetJointState(self._body, j, targetValue=float(q[k]),
                              targetVelocity=float(qd[k]))
        self._read_state()

    def _read_state(self) -> None:
        s = self._pb_states(self._body, self._indices)
        self._q = [x[0] for x in s]
        self._qd = [x[1] for x in s]

    @staticmethod
    def _check_mass(mass: float) -> float:
        m = float(mass)
        if not (math.isfinite(m) and m >= 0.0):
            raise ValueError(f'payload mass must be finite and >= 0 kg, got {mass!r}')
        return m

    # ----------------------------------------------------------------------------------
    # public API

    @property
    def params(self) -> RobotParams:
        """Return the parameters the model was built with (payload mass may differ now)."""
        return self._params

    @property
    def payload_mass(self) -> float:
        """Return the current payload mass, kg."""
        return self._payload_mass

    @property
    def time(self) -> float:
        """Return the simulated time since the last :meth:`reset`, s."""
        return self._steps * self._dt

    @property
    def n(self) -> int:
        """Return the number of joints."""
        return self._n

    def reset(self, q0: Optional[Sequence[float]] = None,
              payload_mass: Optional[float] = None) -> None:
        """
        Restart the simulation from rest.

        Parameters
        ----------
        q0 : sequence of float, optional
            Initial joint positions, rad (within the position limits), default zero (or
            the limit nearest zero).  The velocity is 0.
        payload_mass : float, optional
            New payload mass, kg; ``None`` keeps the current one.

        Notes
        -----
        The PyBullet world is rebuilt, the friction solver's state (warm start) cleared,
        the simulated time set to 0 and the last applied/friction torques to 0.  A run after
        ``reset`` is bit-identical to the same run on a fresh model.

        """
        n = self._n
        q = params_initial(n, self._lower, self._upper) if q0 is None else _vector('q0', q0, n)
        for k, name in enumerate(self.joint_names):
            if not self._lower[k] <= q[k] <= self._upper[k]:
                raise ValueError(f'q0: {name} = {q[k]} rad outside the position limits '
                                 f'[{self._lower[k]}, {self._upper[k]}]')
        mass = self._payload_mass if payload_mass is None else self._check_mass(payload_mass)
        self._build(mass)
        self._set_state(q, self._zeros)
        self._solver.reset()
        self._steps = 0
        self._last_tau = (0.0,) * n
        self._last_friction = (0.0,) * n
        self._last_limit = (0.0,) * n
        self._last_motor_torque = (0.0,) * n
        self._reset_actuator(q)

    def _reset_actuator(self, q: Sequence[float]) -> None:
        """Put the motor side at rest in static balance, restart the actuator and noise."""
        n = self._n
        if self._compliant:
            self._check_compliance()
            self._limit_solver.reset()
            # The spring carries the links' gravity, k (theta - q) = g(q): at rest, as a
            # braked arm is, with no jump when the first command (the holding torque) comes.
            gravity = self._pb_inverse_dynamics(self._body, list(q), self._zeros, self._zeros)
            self._theta = [float(q[i]) + gravity[i] / self._stiffness[i] for i in range(n)]
        else:
            self._theta = [float(x) for x in q]
        self._theta_d = [0.0] * n
        if self._actuator is not None:
            self._actuator.reset()
        self._encoder_rng = np.random.Generator(np.random.PCG64(
            np.random.SeedSequence(self._params.noise_seed).spawn(2)[1]))
        self._reading = None

    def _check_compliance(self) -> None:
        """
        Refuse a stiffness the substep cannot integrate (ValueError naming the limit).

        The spring is explicit (symplectic Euler, like PyBullet's own step: no numerical
        damping); it is stable up to w dt = 2 and its frequency is 4.7 % high at w dt = 1, so
        the highest natural frequency of the two-mass joints at the current position must
        stay within w dt <= 1 (the damper, explicit too, within d dt / J <= 1).
        """
        n = self._n
        m = np.zeros((2 * n, 2 * n))
        m[:n, :n] = np.diag(self._armature)
        m[n:, n:] = np.array(self._pb_mass_matrix(self._body, list(self._q)))
        coupling = np.block([[np.eye(n), -np.eye(n)], [-np.eye(n), np.eye(n)]])
        chol_inv = np.linalg.inv(np.linalg.cholesky(m))
        for name, values, limit in (('joint_stiffness', self._stiffness_array, 1.0),
                                    ('joint_damping', self._damping_array, 1.0)):
            full = coupling * np.concatenate([values, values])[:, None]
            rate = float(np.linalg.eigvalsh(chol_inv @ full @ chol_inv.T).max())
            value = math.sqrt(max(rate, 0.0)) if name == 'joint_stiffness' else rate
            if value * self._dt > limit:
                what = (f'its highest two-mass natural frequency is {value / (2 * math.pi):.1f}'
                        f' Hz' if name == 'joint_stiffness' else f'its damping rate is '
                        f'{value:.1f} 1/s')
                raise ValueError(
                    f'RobotParams.{name}: {values.tolist()}: at the position {list(self._q)}, '
                    f'{what}, beyond what a substep of {self._dt} s integrates (at most '
                    f'{limit / self._dt / (2 * math.pi if name == "joint_stiffness" else 1):.1f}'
                    f'{" Hz" if name == "joint_stiffness" else " 1/s"}); lower it or the '
                    f'substep')

    def set_payload(self, mass: float) -> None:
        """
        Change the payload mass at run time, keeping the current state and time.

        Parameters
        ----------
        mass : float
            Payload mass, kg (>= 0).  Its inertia scales with the mass.

        Notes
        -----
        Rebuilds the PyBullet world (about a millisecond); the joint positions and
        velocities are carried over exactly.

        """
        m = self._check_mass(mass)
        q, qd = list(self._q), list(self._qd)
        old = self._payload_mass
        self._build(m)
        self._set_state(q, qd)
        if self._compliant:
            try:
                self._check_compliance()   # a lighter payload raises the frequencies
            except ValueError:
                self._build(old)           # refused: the model stays as it was
                self._set_state(q, qd)
                raise

    def step(self, tau: Sequence[float]) -> None:
        """
        Advance one physics substep of ``params.substep`` with joint torque ``tau``.

        Parameters
        ----------
        tau : sequence of float
            Commanded joint torques, N m (one per joint); clipped to
            ``params.effort_limits``.

        """
        self._substep(*self._clip(tau))

    def advance(self, tau: Sequence[float], n_substeps: int) -> None:
        """
        Advance ``n_substeps`` substeps holding ``tau`` constant (zero-order hold).

        Parameters
        ----------
        tau : sequence of float
            Commanded joint torques, N m (one per joint); clipped to
            ``params.effort_limits``.
        n_substeps : int
            Number of substeps (>= 0).

        """
        n = int(n_substeps)
        if n != n_substeps or n < 0:
            raise ValueError(f'n_substeps must be a non-negative integer, got {n_substeps!r}')
        clipped = self._clip(tau)
        substep = self._substep
        for _ in range(n):
            substep(*clipped)

    def _clip(self, tau: Sequence[float]) -> Tuple[float, ...]:
        if self._n == 3:
            try:
                t0, t1, t2 = tau
                t0 = float(t0)
                t1 = float(t1)
                t2 = float(t2)
            except (TypeError, ValueError) as exc:
                raise ValueError(f'tau: expected 3 numbers, got {tau!r}') from exc
            if not (math.isfinite(t0) and math.isfinite(t1) and math.isfinite(t2)):
                raise ValueError(f'tau: must be finite, got {tau!r}')
            e0, e1, e2 = self._effort
            return (min(max(t0, -e0), e0), min(max(t1, -e1), e1), min(max(t2, -e2), e2))
        try:
            t = [float(x) for x in tau]
        except (TypeError, ValueError) as exc:
            raise ValueError(f'tau: expected {self._n} numbers, got {tau!r}') from exc
        if len(t) != self._n:
            raise ValueError(f'tau: expected {self._n} numbers, got {tau!r}')
        if not all(math.isfinite(x) for x in t):
            raise ValueError(f'tau: must be finite, got {tau!r}')
        return tuple(min(max(x, -e), e) for x, e in zip(t, self._effort))

    def _substep_actuated(self, *tau: float) -> None:
        """One substep through the actuator (delay, lag, ripple, noise), then the joints."""
        motor = self._actuator.torque(tau, self._theta if self._compliant else self._q)
        self._dynamics(*motor)
        self._last_tau = tau
        self._last_motor_torque = motor

    def _compliant_n(self, *tau: float) -> None:
        """One substep of two-mass joints, any number of them: as _compliant3, in numpy."""
        body = self._body
        dt = self._dt
        q = self._q
        qd = np.array(self._qd)
        theta = np.array(self._theta)
        theta_d = np.array(self._theta_d)
        spring = self._stiffness_array * (theta - np.array(q)) + \
            self._damping_array * (theta_d - qd)
        fv = -self._viscous_array * theta_d
        v_motor = theta_d + dt * (np.array(tau) + fv - spring) / self._armature_array
        f, _, v_motor = self._solver.solve(self._motor_minv, v_motor.tolist(), dt)
        minv = np.linalg.inv(np.array(self._pb_mass_matrix(body, q)))
        h = np.array(self._pb_inverse_dynamics(body, q, self._qd, self._zeros))
        qa = np.array(q)
        vlo = np.minimum((self._lower_array - qa) / dt, 0.0)
        vup = np.maximum((self._upper_array - qa) / dt, 0.0)
        v_free = qd + dt * (minv @ (spring - h))
        _, lim, _ = self._limit_solver.solve(minv.tolist(), v_free.tolist(), dt,
                                             vlo.tolist(), vup.tolist())
        forces = spring + np.array(lim)
        self._pb_motor(body, self._indices, pybullet.TORQUE_CONTROL, forces=forces.tolist())
        self._pb_step()
        s = self._pb_states(body, self._indices)
        self._q = [x[0] for x in s]
        self._qd = [x[1] for x in s]
        self._theta_d = list(v_motor)
        self._theta = (theta + dt * np.array(v_motor)).tolist()
        self._steps += 1
        self._last_tau = tuple(tau)
        self._last_friction = tuple((fv + np.array(f)).tolist())
        self._last_limit = tuple(lim)

    def _compliant3(self, t0: float, t1: float, t2: float) -> None:
        """
        One substep of three two-mass joints (plain floats: the AT2's hot path).

        Symplectic Euler for both sides, as PyBullet steps the links: the transmission's
        torque ``k (theta - q) + d (theta' - q')`` at the start of the substep drives the
        rotor (with the motor torque and the friction, solved implicitly there) and the
        links (with gravity, Coriolis and the stops); then both positions advance with the
        new velocities.
        """
        body = self._body
        dt = self._dt
        q = self._q
        qd = self._qd
        q0, q1, q2 = q
        v0, v1, v2 = qd
        th0, th1, th2 = self._theta
        w0, w1, w2 = self._theta_d
        k0, k1, k2 = self._stiffness
        c0, c1, c2 = self._damping
        s0 = k0 * (th0 - q0) + c0 * (w0 - v0)
        s1 = k1 * (th1 - q1) + c1 * (w1 - v1)
        s2 = k2 * (th2 - q2) + c2 * (w2 - v2)
        # Motor side: J theta'' = tau - viscous theta' - spring + friction (friction implicit).
        ja0, ja1, ja2 = self._armature
        b0, b1, b2 = self._viscous
        fv0 = -b0 * w0
        fv1 = -b1 * w1
        fv2 = -b2 * w2
        f, _, vm = self._solve3(
            self._motor_minv, (w0 + dt * (t0 + fv0 - s0) / ja0, w1 + dt * (t1 + fv1 - s1) / ja1,
                               w2 + dt * (t2 + fv2 - s2) / ja2), dt, _UNBOUNDED3[0],
            _UNBOUNDED3[1])
        # Link side: M_links q'' = spring - h + stops (PyBullet's own inertia, no armature).
        r0, r1, r2 = self._pb_mass_matrix(body, q)
        i00, i01, i02, i11, i12, i22 = _inverse_sym3(r0[0], r0[1], r0[2], r1[1], r1[2], r2[2])
        h0, h1, h2 = self._pb_inverse_dynamics(body, q, qd, [0.0, 0.0, 0.0])
        e0 = s0 - h0
        e1 = s1 - h1
        e2 = s2 - h2
        lo0, lo1, lo2 = self._lower
        up0, up1, up2 = self._upper
        vlo = (min((lo0 - q0) / dt, 0.0), min((lo1 - q1) / dt, 0.0),
               min((lo2 - q2) / dt, 0.0))
        vup = (max((up0 - q0) / dt, 0.0), max((up1 - q1) / dt, 0.0),
               max((up2 - q2) / dt, 0.0))
        minv = ((i00, i01, i02), (i01, i11, i12), (i02, i12, i22))
        vfree = (v0 + dt * (i00 * e0 + i01 * e1 + i02 * e2),
                 v1 + dt * (i01 * e0 + i11 * e1 + i12 * e2),
                 v2 + dt * (i02 * e0 + i12 * e1 + i22 * e2))
        _, lim, _ = self._limit_solver.solve3(minv, vfree, dt, vlo, vup)
        self._pb_motor(body, self._indices, pybullet.TORQUE_CONTROL,
                       forces=[s0 + lim[0], s1 + lim[1], s2 + lim[2]])
        self._pb_step()
        s = self._pb_states(body, self._indices)
        a, b, c = s
        self._q = [a[0], b[0], c[0]]
        self._qd = [a[1], b[1], c[1]]
        m0, m1, m2 = vm
        self._theta_d = [m0, m1, m2]
        self._theta = [th0 + dt * m0, th1 + dt * m1, th2 + dt * m2]
        self._steps += 1
        self._last_tau = (t0, t1, t2)
        self._last_friction = (fv0 + f[0], fv1 + f[1], fv2 + f[2])
        self._last_limit = lim

    def _substep_n(self, *tau: float) -> None:
        """One substep for any number of joints: the same steps as _substep3, in numpy."""
        body = self._body
        dt = self._dt
        q = self._q
        qd = np.array(self._qd)
        minv = self._inverse_mass_n(q)
        h = np.array(self._pb_inverse_dynamics(body, q, self._qd, self._zeros))
        fv = -self._viscous_array * qd
        acc = minv @ (np.array(tau) + fv - h)
        qa = np.array(q)
        vlo = np.minimum((self._lower_array - qa) / dt, 0.0)
        vup = np.maximum((self._upper_array - qa) / dt, 0.0)
        f, lim, _ = self._solver.solve(minv.tolist(), (qd + dt * acc).tolist(), dt,
                                       vlo.tolist(), vup.tolist())
        p = np.array(f) + np.array(lim)
        acc += minv @ p
        forces = np.array(tau) + fv + p - self._armature_array * acc
        self._pb_motor(body, self._indices, pybullet.TORQUE_CONTROL, forces=forces.tolist())
        self._pb_step()
        s = self._pb_states(body, self._indices)
        self._q = [x[0] for x in s]
        self._qd = [x[1] for x in s]
        self._steps += 1
        self._last_tau = tuple(tau)
        self._last_friction = tuple((fv + np.array(f)).tolist())
        self._last_limit = tuple(lim)

    def _substep3_native(self, t0: float, t1: float, t2: float) -> None:
        """Do _substep3 in C (the extension's Rigid3): the same PyBullet calls, the same bits."""
        self._q, self._qd, self._last_friction, self._last_limit = self._native_step(
            self._q, self._qd, t0, t1, t2)
        self._steps += 1
        self._last_tau = (t0, t1, t2)

    def _substep3(self, t0: float, t1: float, t2: float) -> None:
        # Hot path: plain floats only (numpy on 3-vectors is several times slower).
        body = self._body
        dt = self._dt
        q = self._q
        qd = self._qd
        q0, q1, q2 = q
        v0, v1, v2 = qd
        i00, i01, i02, i11, i12, i22 = self._inverse_mass(q)
        h0, h1, h2 = self._pb_inverse_dynamics(body, q, qd, [0.0, 0.0, 0.0])
        ja0, ja1, ja2 = self._armature
        b0, b1, b2 = self._viscous
        fv0 = -b0 * v0
        fv1 = -b1 * v1
        fv2 = -b2 * v2
        e0 = t0 + fv0 - h0
        e1 = t1 + fv1 - h1
        e2 = t2 + fv2 - h2
        acc0 = i00 * e0 + i01 * e1 + i02 * e2
        acc1 = i01 * e0 + i11 * e1 + i12 * e2
        acc2 = i02 * e0 + i12 * e1 + i22 * e2
        # Velocity bounds from the position limits (inelastic stop exactly at the limit).
        lo0, lo1, lo2 = self._lower
        up0, up1, up2 = self._upper
        vlo = (min((lo0 - q0) / dt, 0.0), min((lo1 - q1) / dt, 0.0),
               min((lo2 - q2) / dt, 0.0))
        vup = (max((up0 - q0) / dt, 0.0), max((up1 - q1) / dt, 0.0),
               max((up2 - q2) / dt, 0.0))
        minv = ((i00, i01, i02), (i01, i11, i12), (i02, i12, i22))
        vfree = (v0 + dt * acc0, v1 + dt * acc1, v2 + dt * acc2)
        # The solver's three-joint path itself: solve() would check the sizes and copy the
        # bounds into tuples again, every substep (the same computation, measured ~0.3 us).
        f, lim, _ = self._solve3(minv, vfree, dt, vlo, vup)
        p0 = f[0] + lim[0]
        p1 = f[1] + lim[1]
        p2 = f[2] + lim[2]
        acc0 += i00 * p0 + i01 * p1 + i02 * p2
        acc1 += i01 * p0 + i11 * p1 + i12 * p2
        acc2 += i02 * p0 + i12 * p1 + i22 * p2
        # Torque for PyBullet (no rotor inertia there): tau_net - armature * q''.
        self._pb_motor(body, self._indices, pybullet.TORQUE_CONTROL,
                       forces=[t0 + fv0 + p0 - ja0 * acc0,
                               t1 + fv1 + p1 - ja1 * acc1,
                               t2 + fv2 + p2 - ja2 * acc2])
        self._pb_step()
        s = self._pb_states(body, self._indices)
        s0, s1, s2 = s
        self._q = [s0[0], s1[0], s2[0]]
        self._qd = [s0[1], s1[1], s2[1]]
        self._steps += 1
        self._last_tau = (t0, t1, t2)
        self._last_friction = (fv0 + f[0], fv1 + f[1], fv2 + f[2])
        self._last_limit = lim

    def true_position(self) -> np.ndarray:
        """Return the true joint positions, rad (a copy)."""
        return np.array(self._q, dtype=float)

    def true_velocity(self) -> np.ndarray:
        """Return the true joint velocities, rad/s (a copy)."""
        return np.array(self._qd, dtype=float)

    def measured_position(self) -> np.ndarray:
        """
        Return the encoder reading: the true position rounded to whole counts, rad.

        Returns
        -------
        numpy.ndarray
            ``round(q / res) * res`` with ``res = params.encoder_resolution``; of a
            compliant joint with the encoder on the motor side the rotor's angle ``theta``
            instead of ``q``, and with ``encoder_noise`` the angle plus the noise (one draw
            per state: reading a state twice gives the same values).

        """
        res = self._resolution
        if self._exact_encoder:   # the rigid joint's noise-free encoder: as it always was
            return np.round(np.array(self._q, dtype=float) / res) * res
        # One reading per state: the node reads a state twice (to publish it, then as the
        # previous sample), and the noise must be the same both times.
        if self._reading is None or self._reading[0] != self._steps:
            angle = np.array(self._theta if self._encoder_on_motor else self._q, dtype=float)
            if self._encoder_noise > 0.0:
                angle = angle + self._encoder_noise * self._encoder_rng.standard_normal(
                    self._n)
            self._reading = (self._steps, np.round(angle / res) * res)
        return self._reading[1].copy()

    def motor_position(self) -> np.ndarray:
        """
        Return the rotor angle at the joint's scale (over the gear ratio), rad (a copy).

        The same as :meth:`true_position` for a rigid joint.
        """
        return np.array(self._theta if self._compliant else self._q, dtype=float)

    def motor_velocity(self) -> np.ndarray:
        """Return the rotor's velocity at the joint's scale, rad/s (a rigid joint's own)."""
        return np.array(self._theta_d if self._compliant else self._qd, dtype=float)

    def actuator_torque(self) -> np.ndarray:
        """
        Return the torque the motor produced over the last substep, N m (at the joint).

        The clipped command after the transport delay, the current loop's lag, ripple and
        noise; the clipped command itself (:meth:`applied_torque`) without them.
        """
        return np.array(self._last_motor_torque if self._actuator is not None
                        else self._last_tau, dtype=float)

    def friction_torque(self) -> np.ndarray:
        """
        Return the friction torque of the last substep, N m.

        Returns
        -------
        numpy.ndarray
            Viscous + Coulomb/Stribeck/stiction torque on each joint (on the rotor of a
            compliant joint), with the sign it acts (opposing motion).  Joint-limit
            reactions are not included.

        """
        return np.array(self._last_friction, dtype=float)

    def applied_torque(self) -> np.ndarray:
        """Return the commanded torque of the last substep after clipping, N m."""
        return np.array(self._last_tau, dtype=float)

    def mass_matrix(self, q: Optional[Sequence[float]] = None) -> np.ndarray:
        """
        Return the joint-space inertia including the armature, kg m^2.

        Parameters
        ----------
        q : sequence of float, optional
            Joint positions, rad; default the current true position.

        Returns
        -------
        numpy.ndarray
            n x n matrix ``M_links(q) + diag(armature)``.

        """
        qq = list(self._q) if q is None else _vector('q', q, self._n)
        m = np.array(self._pb_mass_matrix(self._body, qq), dtype=float)
        return m + np.diag(self._armature)

    def bias_torque(self, q: Optional[Sequence[float]] = None,
                    qd: Optional[Sequence[float]] = None) -> np.ndarray:
        """
        Return gravity + Coriolis/centrifugal joint torque ``h(q, qd)``, N m.

        Parameters
        ----------
        q : sequence of float, optional
            Joint positions, rad; default the current true position.
        qd : sequence of float, optional
            Joint velocities, rad/s; default the current true velocity (pass zeros for
            the gravity torque alone).

        Returns
        -------
        numpy.ndarray
            The torque that holds the arm at zero acceleration (no friction), shape (n,).

        """
        qq = list(self._q) if q is None else _vector('q', q, self._n)
        vv = list(self._qd) if qd is None else _vector('qd', qd, self._n)
        h = self._pb_inverse_dynamics(self._body, qq, vv, self._zeros)
        return np.array(h, dtype=float)

    def stability_measure(self, m_bar: Sequence[float],
                          q: Optional[Sequence[float]] = None) -> float:
        """
        Return the TDC stability measure ``||I - M(q)^-1 diag(m_bar)||_2``.

        Parameters
        ----------
        m_bar : sequence of float
            Diagonal of the controller's constant inertia estimate, kg m^2 (a full n x n
            matrix is accepted too).
        q : sequence of float, optional
            Joint positions, rad; default the current true position.

        Returns
        -------
        float
            Spectral norm (largest singular value); TDC is stable for values below 1.

        """
        n = self._n
        mb = np.asarray(m_bar, dtype=float)
        if mb.shape == (n, n) or (mb.shape == (n,) and n != 3):
            mb = np.diag(mb) if mb.ndim == 1 else mb
            e = np.eye(n) - np.linalg.solve(self.mass_matrix(q), mb)
            return float(np.linalg.norm(e, 2))
        if mb.shape != (n,):
            raise ValueError(f'm_bar: expected {n} values or a {n} x {n} matrix, '
                             f'got {m_bar!r}')
        # Diagonal M-bar on three joints (published at every step): plain floats.
        qq = list(self._q) if q is None else _vector('q', q, 3)
        i00, i01, i02, i11, i12, i22 = self._inverse_mass(qq)
        d0, d1, d2 = (float(x) for x in mb)
        return _spectral_norm3(((1.0 - i00 * d0, -i01 * d1, -i02 * d2),
                                (-i01 * d0, 1.0 - i11 * d1, -i12 * d2),
                                (-i02 * d0, -i12 * d1, 1.0 - i22 * d2)))

    def _inverse_mass_n(self, q: list) -> np.ndarray:
        """Return (M_links(q) + diag(armature))^-1 as an n x n array."""
        m = np.array(self._pb_mass_matrix(self._body, q))
        m[np.diag_indices(self._n)] += self._armature_array
        return np.linalg.inv(m)

    def _inverse_mass(self, q: list) -> tuple[float, ...]:
        """Return (M_links(q) + diag(armature))^-1 as its six upper entries, plain floats."""
        r0, r1, r2 = self._pb_mass_matrix(self._body, q)
        ja0, ja1, ja2 = self._armature
        return _inverse_sym3(r0[0] + ja0, r0[1], r0[2], r1[1] + ja1, r1[2], r2[2] + ja2)

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if not self._closed:
            self._closed = True
            try:
                self._client.disconnect()
            except pybullet.error:
                pass

    def __enter__(self) -> 'PumaModel':
        """Return self (context-manager support)."""
        return self

    def __exit__(self, *exc_info: object) -> None:
        """Close the model."""
        self.close()
