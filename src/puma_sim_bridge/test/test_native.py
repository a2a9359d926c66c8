"""
The C extension of the three-joint hot path computes the Python code's bits (native.py).

Every output is compared as ``float.hex`` (which tells -0.0 from 0.0 and shows a nan), over
many thousands of random solves in every branch of the friction law and over whole random
trajectories of the model; the closed loops are compared in tde_experiments
(test_native_loop.py).  The comparisons need the extension: the unit tier runs the sources
without a build, and so takes the Python code alone (the fallback, tested here too); the
node tier runs against the colcon build, where the extension must be in use.
"""

import math
import os
import random
import subprocess
import sys

import numpy as np
import pytest

from puma_sim_bridge import native
from puma_sim_bridge.friction import FrictionSolver
from puma_sim_bridge.model import PumaModel, RobotParams

#: The comparisons need the colcon build (the extension): the node tier, not the unit tier.
needs_extension = pytest.mark.node


def _hex(values):
    """Return nested floats as float.hex strings (exact, signed zeros and nan included)."""
    if isinstance(values, (tuple, list)):
        return tuple(_hex(x) for x in values)
    return float(values).hex()


def _pair(monkeypatch, *args, **kwargs):
    """Return (C solver, Python solver) built with the same arguments."""
    c_solver = FrictionSolver(*args, **kwargs)
    monkeypatch.setattr(native, 'enabled', False)
    py_solver = FrictionSolver(*args, **kwargs)
    monkeypatch.undo()
    assert c_solver.native is not None and py_solver.native is None
    return c_solver, py_solver


def _random_minv(rng):
    """Return a random symmetric positive definite 3 x 3 inverse inertia, nested tuples."""
    a = [[rng.gauss(0.0, 1.0) for _ in range(3)] for _ in range(3)]
    scale = 10.0 ** rng.uniform(-1.0, 1.5)
    m = [[scale * (sum(a[i][k] * a[j][k] for k in range(3)) + (0.3 if i == j else 0.0))
          for j in range(3)] for i in range(3)]
    return tuple(tuple(row) for row in m)


def _random_velocity(rng, c_fs):
    """Return a joint velocity around the stick bound c * Fs (both branches, both signs)."""
    kind = rng.random()
    if kind < 0.05:
        return rng.choice((0.0, -0.0, c_fs, -c_fs))   # rest, and the exact stick bound
    return rng.choice((-1.0, 1.0)) * c_fs * 10.0 ** rng.uniform(-2.0, 3.0)


def _random_bounds(rng, v_free):
    """Return (lo, hi): unbounded, or a stop near the velocity on some joints."""
    lo, hi = [], []
    for v in v_free:
        kind = rng.random()
        if kind < 0.5:
            lo.append(-math.inf)
            hi.append(math.inf)
        elif kind < 0.6:
            lo.append(rng.choice((0.0, -0.0)))
            hi.append(rng.choice((0.0, -0.0)))
        else:
            lo.append(min(-abs(v) * rng.random(), 0.0))
            hi.append(max(abs(v) * rng.random(), 0.0))
    return tuple(lo), tuple(hi)


SOLVER_CASES = [
    # (coulomb, stiction, stribeck velocity, enabled, max_sweeps, tolerance)
    ((6.0, 6.0, 3.0), (7.5, 7.5, 3.75), 0.01, True, 100, 1e-13),   # the AT2's
    ((6.0, 6.0, 3.0), (7.5, 7.5, 3.75), 0.01, False, 100, 1e-13),  # friction off
    ((6.0, 6.0, 3.0), (6.0, 7.5, 3.0), (1e-6, 0.5, 3.0), True, 100, 1e-13),  # Fs = Fc
    ((0.0, 2.0, 3.0), (7.5, 2.5, 30.0), (0.001, 0.05, 10.0), True, 100, 0.0),
    ((6.0, 6.0, 3.0), (7.5, 7.5, 3.75), 0.01, True, 2, 1e-13),     # sweeps run out
]


@needs_extension
@pytest.mark.parametrize('case', range(len(SOLVER_CASES)))
def test_the_c_solve_equals_the_python_solve_bit_for_bit(monkeypatch, case):
    fc, fs, vs, enabled, sweeps, tol = SOLVER_CASES[case]
    c_solver, py_solver = _pair(monkeypatch, fc, fs, vs, enabled=enabled, max_sweeps=sweeps,
                                velocity_tolerance=tol)
    rng = random.Random(1234 + case)
    branches = set()
    for k in range(4000):
        if k % 100 == 0:   # sequences of solves, warm-started from the previous one
            c_solver.reset()
            py_solver.reset()
        minv = _random_minv(rng)
        dt = rng.choice((0.0005, 0.001, 10.0 ** rng.uniform(-5.0, -2.0)))
        v_free = tuple(_random_velocity(rng, dt * minv[i][i] * fs[i]) for i in range(3))
        lo, hi = _random_bounds(rng, v_free)
        c_out = c_solver.solve3(minv, v_free, dt, lo, hi)
        py_out = py_solver.solve3(minv, v_free, dt, lo, hi)
        assert _hex(c_out) == _hex(py_out), (k, minv, v_free, dt, lo, hi)
        assert (c_solver.last_sweeps, c_solver.last_converged) == \
            (py_solver.last_sweeps, py_solver.last_converged)
        f, lim, v = py_out
        branches.update(('stick' if v[i] == 0.0 and lim[i] == 0.0 else 'slide',
                         'limit' if lim[i] != 0.0 else 'free') for i in range(3))
    assert c_solver.native.warm_start == (tuple(py_solver._f), tuple(py_solver._l))
    assert {('stick', 'free'), ('slide', 'free'), ('slide', 'limit')} <= branches


@needs_extension
def test_the_c_solve_through_solve_and_the_stribeck_region(monkeypatch):
    # Speeds from below the Stribeck velocity to far beyond it, one joint at a time,
    # through the public solve() (its checks, then the same three-joint path).
    c_solver, py_solver = _pair(monkeypatch, (6.0, 6.0, 3.0), (7.5, 7.5, 3.75), 0.01)
    minv = ((2.0, 0.1, 0.0), (0.1, 2.0, 0.2), (0.0, 0.2, 4.0))
    dt = 0.0005
    for a in np.geomspace(dt * 2.0 * 7.5 * (1.0 + 1e-12), 10.0, 3000):
        for v_free in ((a, 0.0, 0.0), (0.0, -a, 0.0), (0.0, 0.0, a), (a, -a, a / 3.0)):
            assert _hex(c_solver.solve(minv, v_free, dt)) == \
                _hex(py_solver.solve(minv, v_free, dt))
            assert c_solver.last_sweeps == py_solver.last_sweeps


@needs_extension
def test_the_c_solve_refuses_what_the_python_solve_refuses(monkeypatch):
    c_solver, py_solver = _pair(monkeypatch, (6.0, 6.0, 3.0), (7.5, 7.5, 3.75), 0.01)
    minv = ((2.0, 0.1, 0.0), (0.1, 2.0, 0.2), (0.0, 0.2, 4.0))
    inf3 = (math.inf,) * 3
    bad = [
        ((minv[:2], (0.0,) * 3, 0.0005, tuple(-x for x in inf3), inf3), ValueError),
        ((minv, (0.0,) * 3, 0.0005, (0.0, 0.0), inf3), ValueError),
        ((minv, (0.0, 'x', 0.0), 0.0005, tuple(-x for x in inf3), inf3), TypeError),
        ((minv, (0.0,) * 3, None, tuple(-x for x in inf3), inf3), TypeError),
        ((((0.0, 0.0, 0.0),) * 3, (0.0,) * 3, 0.0005, tuple(-x for x in inf3), inf3),
         ZeroDivisionError),
    ]
    for args, error in bad:
        for solver in (c_solver, py_solver):
            with pytest.raises(error):
                solver.solve3(*args)
    with pytest.raises(TypeError):
        c_solver.solve3(minv, (0.0,) * 3, 0.0005)


def _trajectory(params, steps, seed):
    """Return every substep's outputs of a model under random torques, as float.hex."""
    rng = np.random.default_rng(seed)
    out = []
    with PumaModel(params) as model:
        limits = np.array(params.effort_limits)
        tau = model.bias_torque()
        for k in range(steps):
            if k % 50 == 0:
                tau = model.bias_torque() + rng.uniform(-1.2, 1.2, 3) * limits
            if k == steps // 2:
                model.set_payload(0.5)
            model.step(tau)
            out.append(_hex((model.true_position().tolist(), model.true_velocity().tolist(),
                             model.friction_torque().tolist(), model._last_limit,
                             model.motor_position().tolist())))
    return out


MODEL_CASES = {
    'at2': RobotParams(),
    # Narrow position limits: the stops act again and again.
    'stops': RobotParams(position_lower=(-0.05, -0.02, -0.1), position_upper=(0.05, 0.3, 0.1)),
    'friction_off': RobotParams(friction_enabled=False, payload_mass=0.0),
    'actuated': RobotParams(current_loop_bandwidth=500.0, transport_delay=0.001,
                            torque_noise=(0.05,), torque_ripple=(0.5,),
                            torque_ripple_cycles=(2880.0,)),
    'compliant': RobotParams(joint_stiffness=(30000.0, 30000.0, 15000.0),
                             joint_damping=(10.0, 10.0, 4.0),
                             position_lower=(-0.05, -0.02, -0.1),
                             position_upper=(0.05, 0.3, 0.1)),
}


@needs_extension
@pytest.mark.parametrize('name', sorted(MODEL_CASES))
def test_the_c_substep_equals_the_python_substep_bit_for_bit(monkeypatch, name):
    params = MODEL_CASES[name]
    fast = _trajectory(params, 3000, 7)
    monkeypatch.setattr(native, 'enabled', False)
    slow = _trajectory(params, 3000, 7)
    assert len(fast) == len(slow)
    for k, (a, b) in enumerate(zip(fast, slow)):
        assert a == b, k


def test_the_python_path_when_the_extension_is_switched_off(monkeypatch):
    monkeypatch.setattr(native, 'enabled', False)
    assert native.fast3() is None
    solver = FrictionSolver((6.0, 6.0, 3.0), (7.5, 7.5, 3.75), 0.01)
    assert solver.native is None
    with PumaModel() as model:
        assert model._native is None and model._substep == model._substep3
        model.step(model.bias_torque())
        assert np.abs(model.true_velocity()).max() < 1e-12   # held: it sticks


def test_the_environment_variable_forces_the_python_path():
    code = 'from puma_sim_bridge import native; print(native.fast3() is None)'
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         env={**os.environ, native.PURE_PYTHON_ENV: '1'},
                         check=True)
    assert out.stdout.strip() == 'True'


@pytest.mark.node  # the tier that runs against the colcon build (see the module docstring)
def test_the_build_uses_the_extension():
    assert native.extension is not None, 'puma_sim_bridge._fast3 is not built'
    if os.environ.get(native.PURE_PYTHON_ENV, '0') in ('', '0'):
        assert native.fast3() is native.extension
        with PumaModel() as model:
            assert model._native is not None and model._solver.native is not None
