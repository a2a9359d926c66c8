"""
Robots the simulator knows: presets (``at2``, ``kuka_iiwa``, ``panda``), robot YAMLs, URDFs.

No ROS in here. A *robot YAML* (``robots/<preset>.yaml`` in this package, or a user's file)
names a URDF and gives what a URDF does not hold: the joints the simulator drives, per-joint
armature, friction, effort limits and encoder resolution, joint limits, the initial
position, the payload, and corrections to the URDF (replaced inertials, dropped links).
Its keys (all physical values are the simulator's parameters of the same names, which
override them):

``urdf``
    ``pybullet_data://<path>`` (the installed pybullet's data folder, never copied here),
    ``package://puma_sim_bridge/<path>`` (this package), or a path relative to the YAML.
``joints``
    The driven joints, in order. Every other movable joint of the URDF is made fixed.
``payload``
    ``{link: NAME, mass: KG}`` when the URDF has a payload link (the AT2), or ``{link:
    NAME, parent: LINK, xyz: [x, y, z], mass: KG}`` to attach one: a point-like sphere of
    radius 0.05 m at ``xyz`` in the parent's frame.
``inertials``
    ``{LINK: {mass: KG, com: [x, y, z], inertia: [ixx, ixy, ixz, iyy, iyz, izz]}}``: replace
    a link's inertial (about the COM, axes parallel to the link frame); mass 0 with a zero
    inertia makes it a massless frame.
``drop_links``
    Links removed with their descendants (a gripper whose inertia is not known).
``parameters``
    ``armature``, ``viscous``, ``coulomb``, ``stiction``, ``stribeck_velocity``,
    ``effort_limits``, ``encoder_resolution``, ``position_lower``, ``position_upper``,
    ``initial_positions``, ``m_bar`` (the preset controller's, for the ground-truth
    stability measure). The simulator's ``substep``, ``gravity`` and
    ``friction_enabled`` are its own parameters, not a robot's: given as overrides only.

A bare URDF (``robot:=/path/arm.urdf``) drives all its movable joints; it has no payload
link unless it has one named ``payload``, and every per-joint parameter must then be given
(a URDF carries no rotor inertia, friction model or encoder).

Every link but the root must have an ``<inertial>`` that PyBullet reads as the URDF means
it (PyBullet gives a link without one 1 kg and 1 kg m^2, zeroes an inertia that is not
physical, and adds a massless link's inertia to the arm): mass >= 0, principal moments >= 0
that satisfy the triangle inequality, no inertia without mass, and on a link a driven joint
moves mass > 0 and a positive definite inertia.

A URDF that needs no change (the AT2's) is loaded as it is; otherwise the derived URDF is
written once per process to a temporary folder: without collision shapes (the arm touches
nothing) and with absolute mesh paths in the text published as ``/robot_description``.
"""

from __future__ import annotations

import atexit
import copy
from dataclasses import dataclass, field, fields
import functools
import hashlib
import math
from pathlib import Path
import shutil
import tempfile
from typing import Any, Mapping, Optional, Sequence
import xml.etree.ElementTree as ET

import numpy as np
import yaml

from puma_sim_bridge.model import PumaModel, RobotParams

__all__ = ['PRESETS', 'ROBOT_PARAMETERS', 'Robot', 'RobotError', 'SIMULATION_FIELDS', 'load_robot',
           'preset_path', 'robot_defaults', 'robot_from_parameters']

PRESETS: tuple[str, ...] = ('at2', 'kuka_iiwa', 'panda')
"""The preset names, each a robot YAML in ``puma_sim_bridge/robots``."""

_ROBOTS_DIR = Path(__file__).parent / 'robots'
_PACKAGE_DIR = Path(__file__).parent
# Per-joint and scalar physical values a robot YAML may give.
_JOINT_FIELDS = ('armature', 'viscous', 'coulomb', 'stiction', 'effort_limits',
                 'position_lower', 'position_upper', 'initial_positions', 'm_bar')
_SCALAR_FIELDS = ('encoder_resolution', 'stribeck_velocity', 'payload_mass')
SIMULATION_FIELDS: tuple[str, ...] = ('substep', 'gravity', 'friction_enabled')
"""The simulator's own settings among RobotParams: overrides only, never a robot YAML's."""
ROBOT_PARAMETERS: tuple[str, ...] = (
    'armature', 'viscous', 'coulomb', 'stiction', 'stribeck_velocity', 'effort_limits',
    'encoder_resolution', 'position_lower', 'position_upper', 'initial_positions', 'm_bar',
    'payload_mass')
"""The simulator's parameters whose defaults are the robot's (its robot YAML)."""
_KEYS = {'urdf', 'joints', 'payload', 'inertials', 'drop_links', 'parameters', 'name'}
# A payload link we attach: solid sphere of radius 0.05 m, 2/5 r^2 per kg.
_PAYLOAD_INERTIA_PER_KG = 0.001


class RobotError(ValueError):
    """A robot configuration that cannot be simulated; the message says which and why."""


@dataclass(frozen=True)
class Robot:
    """
    One robot, ready to simulate: the URDF PyBullet loads and every physical value.

    Attributes
    ----------
    name : str
        Preset name, or the file's stem.
    urdf_path : pathlib.Path
        The URDF PyBullet loads (the original, or the derived one).
    description : str
        URDF text for ``/robot_description`` (mesh paths absolute).
    joint_names : tuple of str
        The driven joints, in order (the URDF's names).
    payload_link : str
        The link whose mass is the payload.
    values : dict
        Every physical value, by parameter name (``armature`` ... ``m_bar``), as loaded and
        overridden; :meth:`params` turns them into :class:`RobotParams`.
    source : str
        Where the robot came from (preset name or file path), for messages.

    """

    name: str
    urdf_path: Path
    description: str
    joint_names: tuple[str, ...]
    payload_link: str
    values: Mapping[str, Any] = field(repr=False)
    source: str = ''

    @property
    def n(self) -> int:
        """Return the number of driven joints."""
        return len(self.joint_names)

    def params(self) -> RobotParams:
        """Return the physical parameters (raises RobotError naming the robot)."""
        kwargs = {f.name: self.values[f.name] for f in fields(RobotParams)
                  if f.name in self.values}
        try:
            return RobotParams(**kwargs)
        except (TypeError, ValueError) as exc:
            raise RobotError(f'robot {self.source}: {exc}') from None

    def model(self, params: Optional[RobotParams] = None) -> PumaModel:
        """Return a new model of this robot (``params`` default :meth:`params`)."""
        try:
            return PumaModel(params or self.params(), str(self.urdf_path),
                             joint_names=self.joint_names, payload_link=self.payload_link)
        except ValueError as exc:
            raise RobotError(f'robot {self.source}: {exc}') from None


def preset_path(name: str) -> Path:
    """Return the robot YAML of a preset (RobotError for an unknown name)."""
    if name not in PRESETS:
        raise RobotError(f'unknown robot preset {name!r}: the presets are '
                         f'{", ".join(PRESETS)}, or give a path to a robot YAML or a URDF')
    return _ROBOTS_DIR / f'{name}.yaml'


def load_robot(robot: str = 'at2', overrides: Optional[Mapping[str, Any]] = None) -> Robot:
    """
    Load a robot: a preset name, a robot YAML path (``.yaml``) or a URDF path (``.urdf``).

    ``overrides`` replaces physical values by parameter name (the simulator's parameters
    that were set; an unknown name is refused). Everything is checked before anything
    runs: a missing file, unknown keys, joint names the URDF does not have or not in its
    order, per-joint values of the wrong length, a link inertial PyBullet would not take
    as written or a non-positive inertia, a non-positive armature, limits in the wrong
    order, an initial position outside them. Raises RobotError with the reason.
    """
    spec = str(robot).strip()
    if not spec:
        raise RobotError('robot: empty; give a preset name '
                         f'({", ".join(PRESETS)}) or a path')
    if spec.endswith('.urdf'):
        config: dict = {'urdf': spec}
        base, name = Path.cwd(), Path(spec).stem
    elif spec.endswith(('.yaml', '.yml')):
        config, base, name = _read_yaml(Path(spec)), Path(spec).resolve().parent, Path(spec).stem
    else:
        path = preset_path(spec)
        config, base, name = _read_yaml(path), path.parent, spec
    return _build_robot(name, spec, config, base, dict(overrides or {}))


def robot_defaults(robot: str = 'at2') -> dict[str, Any]:
    """
    Return the physical values a robot's YAML gives, by parameter name (none for a URDF).

    Only the file is read (RobotError if it cannot be); :func:`load_robot` checks them.
    """
    spec = str(robot).strip()
    if spec.endswith('.urdf'):
        return {}
    config = _read_yaml(Path(spec) if spec.endswith(('.yaml', '.yml')) else preset_path(spec))
    values = dict(config.get('parameters') or {})
    payload = config.get('payload') or {}
    if isinstance(payload, dict) and 'mass' in payload:
        values.setdefault('payload_mass', payload['mass'])
    return {k: v for k, v in values.items() if k in ROBOT_PARAMETERS}


def robot_from_parameters(values: Mapping[str, Any]) -> Robot:
    """
    Return the robot the simulator node builds from its parameter ``values``.

    ``values`` holds the node's parameters by name (``robot`` among them): the robot's
    physical values that are set (None: the robot YAML's) override its YAML, and the
    actuator options and the simulation settings (:data:`SIMULATION_FIELDS`) are taken as
    they are, as the node takes them. What runs the model without the node (the tuner, the
    in-process loop) builds the same robot this way. Raises RobotError.
    """
    given = {k: values[k] for k in ROBOT_PARAMETERS if values.get(k) is not None}
    given.update({k: values[k] for k in (*RobotParams.ACTUATOR_FIELDS, *SIMULATION_FIELDS)
                  if k in values})
    return load_robot(values.get('robot', 'at2'), given)


def _read_yaml(path: Path) -> dict:
    if not path.is_file():
        raise RobotError(f'robot YAML not found: {path}')
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise RobotError(f'robot YAML {path}: not valid YAML: {exc}') from None
    if not isinstance(data, dict):
        raise RobotError(f'robot YAML {path}: expected a mapping at the top level')
    unknown = set(data) - _KEYS
    if unknown:
        raise RobotError(f'robot YAML {path}: unknown keys {sorted(unknown)}; '
                         f'known: {sorted(_KEYS)}')
    if not isinstance(data.get('urdf'), str) or not data['urdf'].strip():
        raise RobotError(f'robot YAML {path}: urdf: expected the URDF (pybullet_data://PATH, '
                         f'package://puma_sim_bridge/PATH or a path), got {data.get("urdf")!r}')
    for key, kind, what in (('joints', list, 'a list of joint names'),
                            ('drop_links', list, 'a list of link names'),
                            ('payload', dict, 'a mapping'), ('inertials', dict, 'a mapping'),
                            ('parameters', dict, 'a mapping')):
        if key in data and not isinstance(data[key], kind):
            raise RobotError(f'robot YAML {path}: {key}: expected {what}, got {data[key]!r}')
    return data


def _resolve_urdf(spec: str, base: Path) -> Path:
    if spec.startswith('pybullet_data://'):
        import pybullet_data
        path = Path(pybullet_data.getDataPath()) / spec[len('pybullet_data://'):]
    elif spec.startswith('package://puma_sim_bridge/'):
        path = _PACKAGE_DIR / spec[len('package://puma_sim_bridge/'):]
    else:
        path = Path(spec) if Path(spec).is_absolute() else base / spec
    if not path.is_file():
        raise RobotError(f'URDF not found: {path} (from {spec!r})')
    return path.resolve()


def _build_robot(name: str, source: str, config: dict, base: Path,
                 overrides: dict) -> Robot:
    urdf = _resolve_urdf(str(config.get('urdf', '')), base)
    try:
        tree = ET.parse(urdf)
    except ET.ParseError as exc:
        raise RobotError(f'URDF {urdf}: not valid XML: {exc}') from None
    root = tree.getroot()
    links = {e.get('name') for e in root.findall('link')}
    joints = {e.get('name'): e for e in root.findall('joint')}
    movable = [e.get('name') for e in root.findall('joint')
               if e.get('type') not in ('fixed', None)]
    names = tuple(str(x) for x in config.get('joints', movable))
    missing = [j for j in names if j not in joints]
    if missing:
        raise RobotError(f'robot {source}: joints {missing} are not in {urdf} '
                         f'(its movable joints: {movable})')
    wrong = [j for j in names if joints[j].get('type') not in ('revolute', 'continuous')]
    if wrong:
        raise RobotError(f'robot {source}: joints {wrong} are not revolute in {urdf}')
    if len(set(names)) != len(names) or not names:
        raise RobotError(f'robot {source}: joints must be distinct and at least one, '
                         f'got {list(names)}')

    changed = False
    drop = [str(x) for x in config.get('drop_links', [])]
    for link in drop:
        if link not in links:
            raise RobotError(f'robot {source}: drop_links: no link {link!r} in {urdf}')
    if drop:
        _drop_links(root, set(drop))
        changed = True
    for joint in root.findall('joint'):
        if joint.get('type') not in ('fixed', None) and joint.get('name') not in names:
            joint.set('type', 'fixed')  # not driven: rigid
            changed = True
    for link, inertial in (config.get('inertials') or {}).items():
        _set_inertial(root, source, str(link), inertial)
        changed = True

    payload = dict(config.get('payload') or {'link': 'payload'})
    payload_link = str(payload.get('link', 'payload'))
    present = {e.get('name') for e in root.findall('link')}
    if 'parent' in payload:
        if payload_link in present:
            raise RobotError(f'robot {source}: payload link {payload_link!r} exists already')
        _attach_payload(root, source, payload_link, str(payload['parent']),
                        payload.get('xyz', [0.0, 0.0, 0.0]), present)
        changed = True
    elif payload_link not in present:
        raise RobotError(f'robot {source}: no payload link {payload_link!r} in {urdf}; '
                         'give payload: {link, parent, xyz} to attach one')

    _check_inertials(root, source, names)

    values: dict[str, Any] = dict(config.get('parameters') or {})
    # The actuator's options (RobotParams.ACTUATOR_FIELDS) are the simulator's, never a
    # robot YAML's: they come as overrides only.
    robot_fields = _JOINT_FIELDS + _SCALAR_FIELDS
    for what, given, known in (('parameters', values, robot_fields),
                               ('overrides', overrides,
                                robot_fields + SIMULATION_FIELDS +
                                RobotParams.ACTUATOR_FIELDS)):
        unknown = set(given) - set(known)
        if unknown:
            raise RobotError(f'robot {source}: unknown {what} {sorted(unknown)}; known: '
                             f'{sorted(known)}')
    if 'mass' in payload:
        values.setdefault('payload_mass', payload['mass'])
    values.update(overrides)
    _check_values(source, names, values)

    description = _description_text(root, urdf.parent)
    path = _write_derived(root, urdf) if changed else urdf
    robot = Robot(name=name, urdf_path=path, description=description, joint_names=names,
                  payload_link=payload_link, values=values, source=source)
    _check_model(robot)
    return robot


def _drop_links(root: ET.Element, drop: set) -> None:
    children: dict[str, list] = {}
    for joint in root.findall('joint'):
        children.setdefault(joint.find('parent').get('link'), []).append(joint)
    todo = list(drop)
    while todo:  # the descendants go too
        for joint in children.get(todo.pop(), []):
            child = joint.find('child').get('link')
            if child not in drop:
                drop.add(child)
                todo.append(child)
    for joint in list(root.findall('joint')):
        if joint.find('child').get('link') in drop:
            root.remove(joint)
    for link in list(root.findall('link')):
        if link.get('name') in drop:
            root.remove(link)


def _numbers(source: str, what: str, value: Any, n: int) -> list[float]:
    try:
        out = [float(x) for x in value]
    except (TypeError, ValueError):
        raise RobotError(f'robot {source}: {what}: expected {n} numbers, got {value!r}') \
            from None
    if len(out) != n or not all(math.isfinite(x) for x in out):
        raise RobotError(f'robot {source}: {what}: expected {n} finite numbers, '
                         f'got {value!r}')
    return out


def _set_inertial(root: ET.Element, source: str, link_name: str, spec: Any) -> None:
    link = next((e for e in root.findall('link') if e.get('name') == link_name), None)
    if link is None:
        raise RobotError(f'robot {source}: inertials: no link {link_name!r} in the URDF')
    if not isinstance(spec, dict) or set(spec) != {'mass', 'com', 'inertia'}:
        raise RobotError(f'robot {source}: inertials.{link_name}: needs exactly mass, com '
                         'and inertia')
    mass = _numbers(source, f'inertials.{link_name}.mass', [spec['mass']], 1)[0]
    com = _numbers(source, f'inertials.{link_name}.com', spec['com'], 3)
    ixx, ixy, ixz, iyy, iyz, izz = _numbers(source, f'inertials.{link_name}.inertia',
                                            spec['inertia'], 6)
    inertia = (ixx, ixy, ixz, iyy, iyz, izz)
    massless = mass == 0.0 and not any(inertia)
    if not massless and (mass <= 0.0 or _inertia_problem(mass, inertia, True)):
        raise RobotError(f'robot {source}: inertials.{link_name}: needs mass > 0 and a '
                         f'positive definite inertia whose principal moments satisfy the '
                         f'triangle inequality (or mass 0 and a zero inertia: a massless '
                         f'frame), got {mass} kg, {spec["inertia"]}')
    old = link.find('inertial')
    if old is not None:
        link.remove(old)
    inertial = ET.SubElement(link, 'inertial')
    ET.SubElement(inertial, 'origin', xyz=' '.join(repr(x) for x in com), rpy='0 0 0')
    ET.SubElement(inertial, 'mass', value=repr(mass))
    ET.SubElement(inertial, 'inertia', ixx=repr(ixx), ixy=repr(ixy), ixz=repr(ixz),
                  iyy=repr(iyy), iyz=repr(iyz), izz=repr(izz))


def _inertia_problem(mass: float, inertia: Sequence[float], moved: bool) -> str:
    """
    Return what is wrong with a link's mass and inertia (ixx ixy ixz iyy iyz izz), or ''.

    PyBullet's importer sets an inertia to zero, with a warning only, unless its principal
    moments are >= 0 and each at most the sum of the other two; it uses a massless link's
    inertia as it is. ``moved``: a driven joint moves the link (M(q) needs it to have mass
    and a positive definite inertia).
    """
    if not (math.isfinite(mass) and all(math.isfinite(x) for x in inertia)):
        return 'mass and inertia must be finite'
    if mass < 0.0:
        return 'the mass is negative'
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    p = np.linalg.eigvalsh(np.array([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]]))
    tol = 1e-12 * max(abs(p[2]), 1e-300)
    if p[0] < -tol or p[2] > p[0] + p[1] + tol:
        return (f'not a physical inertia (principal moments {[float(x) for x in p]}: each '
                '>= 0 and at most the sum of the other two); PyBullet would set it to zero')
    if moved and not (mass > 0.0 and p[0] > 0.0):
        return 'a link that a driven joint moves needs mass > 0 and a positive definite inertia'
    if mass == 0.0 and p[2] > 0.0:
        return ('an inertia without mass (PyBullet would add it to the arm); give the '
                'mass, or a zero inertia for a massless frame')
    return ''


def _check_inertials(root: ET.Element, source: str, names: Sequence[str]) -> None:
    """Check every link's <inertial> but the root's (fixed to the world, it never acts)."""
    driven = {e.find('child').get('link'): e.get('name') for e in root.findall('joint')
              if e.get('name') in names}
    children = {e.find('child').get('link') for e in root.findall('joint')}
    for link in root.findall('link'):
        name = link.get('name')
        if name not in children:
            continue
        where = f'robot {source}: link {name!r}' + \
            (f' (moved by {driven[name]!r})' if name in driven else '')
        inertial = link.find('inertial')
        if inertial is None:
            raise RobotError(f'{where} has no <inertial>: PyBullet would give it 1 kg and '
                             '1 kg m^2 on each axis; give one in the URDF or under inertials: '
                             'in a robot YAML (mass 0 and a zero inertia for a massless frame)')
        mass_el, inertia_el = inertial.find('mass'), inertial.find('inertia')
        try:
            mass = float(mass_el.get('value'))
            inertia = tuple(float(inertia_el.get(k, 0.0)) for k in
                            ('ixx', 'ixy', 'ixz', 'iyy', 'iyz', 'izz'))
        except (AttributeError, TypeError, ValueError):
            raise RobotError(f'{where}: its <inertial> needs <mass value> and <inertia> with '
                             'numbers') from None
        why = _inertia_problem(mass, inertia, name in driven)
        if why:
            raise RobotError(f'{where}: {why}; got mass {mass} kg, inertia {list(inertia)} '
                             '(ixx ixy ixz iyy iyz izz, kg m^2)')


def _attach_payload(root: ET.Element, source: str, name: str, parent: str, xyz: Any,
                    present: set) -> None:
    if parent not in present:
        raise RobotError(f'robot {source}: payload.parent: no link {parent!r} in the URDF')
    offset = _numbers(source, 'payload.xyz', xyz, 3)
    link = ET.SubElement(root, 'link', name=name)
    inertial = ET.SubElement(link, 'inertial')
    ET.SubElement(inertial, 'origin', xyz='0 0 0', rpy='0 0 0')
    ET.SubElement(inertial, 'mass', value='1.0')
    i = repr(_PAYLOAD_INERTIA_PER_KG)
    ET.SubElement(inertial, 'inertia', ixx=i, ixy='0', ixz='0', iyy=i, iyz='0', izz=i)
    joint = ET.SubElement(root, 'joint', name=f'{name}_mount', type='fixed')
    ET.SubElement(joint, 'origin', xyz=' '.join(repr(x) for x in offset), rpy='0 0 0')
    ET.SubElement(joint, 'parent', link=parent)
    ET.SubElement(joint, 'child', link=name)


def _check_values(source: str, names: Sequence[str], values: dict) -> None:
    n = len(names)
    missing = [k for k in _JOINT_FIELDS if k not in values and k != 'm_bar'] + \
        [k for k in ('encoder_resolution',) if k not in values]
    if missing:
        raise RobotError(f'robot {source}: no value for {missing}: a URDF holds no rotor '
                         'inertia, friction model, effort limit or encoder; give them as '
                         'parameters or in a robot YAML')
    for key in _JOINT_FIELDS:
        if key in values:
            values[key] = _numbers(source, key, values[key], n)
    values.setdefault('m_bar', list(values['armature']))
    lower, upper = values['position_lower'], values['position_upper']
    bad = [names[i] for i in range(n) if not lower[i] < upper[i]]
    if bad:
        raise RobotError(f'robot {source}: position limits in the wrong order on {bad}: '
                         f'lower {lower}, upper {upper}')
    q0 = values['initial_positions']
    outside = [names[i] for i in range(n) if not lower[i] <= q0[i] <= upper[i]]
    if outside:
        raise RobotError(f'robot {source}: initial_positions {q0} outside the position '
                         f'limits on {outside}')
    for key in ('armature', 'm_bar'):
        if not all(x > 0.0 for x in values[key]):
            raise RobotError(f'robot {source}: {key} must be > 0 on every joint, '
                             f'got {values[key]}')


def _description_text(root: ET.Element, urdf_dir: Path) -> str:
    """Return the URDF text with mesh paths made absolute (file://), for viewers."""
    tree = copy.deepcopy(root)
    for mesh in tree.iter('mesh'):
        filename = mesh.get('filename', '')
        if filename.startswith('package://'):
            filename = filename[len('package://'):]
        if filename and '://' not in filename and not Path(filename).is_absolute():
            mesh.set('filename', 'file://' + str((urdf_dir / filename).resolve()))
        elif filename and Path(filename).is_absolute():
            mesh.set('filename', 'file://' + filename)
    return ET.tostring(tree, encoding='unicode')


@functools.lru_cache(maxsize=None)
def _temp_dir() -> Path:
    path = Path(tempfile.mkdtemp(prefix='puma_sim_robots_'))
    atexit.register(shutil.rmtree, path, True)
    return path


def _write_derived(root: ET.Element, urdf: Path) -> Path:
    """Write the physics URDF: no collision or visual shapes (nothing is touched or drawn)."""
    tree = copy.deepcopy(root)
    for link in tree.findall('link'):
        for tag in ('collision', 'visual'):
            for element in link.findall(tag):
                link.remove(element)
    text = ET.tostring(tree, encoding='unicode')
    path = _temp_dir() / f'{urdf.stem}_{hashlib.sha1(text.encode()).hexdigest()[:12]}.urdf'
    if not path.exists():
        path.write_text(text)
    return path


def _check_model(robot: Robot) -> None:
    """Build the model once: the URDF's joints, masses and M(q0) are checked there."""
    params = robot.params()
    with robot.model(params) as model:
        model.reset(robot.values['initial_positions'])
        m = model.mass_matrix()
        if not np.all(np.isfinite(m)) or np.linalg.eigvalsh(m).min() <= 0.0:
            raise RobotError(f'robot {robot.source}: the joint-space inertia at the initial '
                             'position is not positive definite')
