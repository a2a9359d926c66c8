"""
The C step of up to three joints computes the Python float step's bits (core/native.py).

Two controllers, one with the C step and one with the Python code, are stepped with the same
random open-loop streams; after every step everything a step writes (the arrays the node and
the recorder read, the state, the pull's bookkeeping, the scalar attributes) is compared as
``float.hex``: every bit of a number (-0.0 is not 0.0, an inf is an inf), and a nan is a nan
(its sign and payload are not compared: where both operands of + or * are nans, x86 returns
the first one, and a compiler may swap the operands of either, CPython's as well). The streams
go through every branch: moving and resting references (joints entering and leaving the
rest on their own, -0.0 and 0.0), stuck joints that the pull lifts, saturation, the four laws
and switches between them (cross-fades, taken by the Python step), resets (the first step),
unequal intervals, 1 to 3 joints, the quiet hold and anti-windup on and off. The
comparisons need the extension: the unit tier runs the sources without a build and so takes
the Python code alone (the fallback, tested here too); the node tier runs against the colcon
build, where the extension must be in use. tde_experiments' test_bit_identical.py checks
whole runs against the numpy-only code.
"""

from collections import Counter
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from tde_fuzzy_controller.core import native
from tde_fuzzy_controller.core.config import ControllerConfig
from tde_fuzzy_controller.core.laws import LawSetup, TdeController
from tde_fuzzy_controller.core.rest import RestConfig

#: The comparisons need the colcon build (the extension): the node tier, not the unit tier.
needs_extension = pytest.mark.node

LAWS = ('tdc', 'tde_ivf', 'tde_tsm', 'tde_fuzzy')
COUNT = 1e-5        # the streams' encoder count, rad
DEADBAND = 2.5e-5   # the quiet hold's band: 2 counts inside, 3 outside


class _Counted:
    """A controller's C step that counts its steps by law (the C type has no hooks)."""

    def __init__(self, step3):
        self._step3 = step3
        self.laws = Counter()

    def step(self, setup, *args):
        effort = self._step3.step(setup, *args)
        if effort is not None:
            self.laws[setup.compensator.law] += 1
        return effort


def _pair(monkeypatch, setup):
    """Return (C controller, Python controller) of ``setup``; the first counts its C steps."""
    fast = TdeController(setup)
    monkeypatch.setattr(native, 'enabled', False)
    slow = TdeController(setup)
    monkeypatch.undo()
    assert fast._native is not None and slow._native is None
    fast._native = _Counted(fast._native)
    return fast, slow


def _config(n, law, switch_time=0.05):
    """Return the default configuration for ``n`` joints, with low limits (saturation)."""
    d = ControllerConfig()

    def per_joint(values):
        return tuple(values[i % 3] for i in range(n))
    return ControllerConfig(joints=tuple(f'j{i}' for i in range(n)), law=law,
                            kp=per_joint(d.kp), kd=per_joint(d.kd), m_bar=per_joint(d.m_bar),
                            effort_limits=per_joint((20.0, 20.0, 10.0)), k=per_joint(d.k),
                            gamma=per_joint((0.4, 0.6, 0.3)), law_switch_time=switch_time)


#: (quiet hold, anti-windup) of the setups a stream switches between.
MODES = {'quiet_aw': [(True, True)], 'quiet': [(True, False)], 'aw': [(False, True)],
         'plain': [(False, False)], 'mixed': [(True, True), (True, False), (False, True),
                                              (False, False)]}


def _setups(n, mode):
    """Return a LawSetup per law and (quiet, anti-windup) of ``mode``, fades of 0-50 ms."""
    setups = []
    for quiet, aw in MODES[mode]:
        rest = RestConfig(deadband=(DEADBAND,) * n, stuck_time=0.01) if quiet else \
            RestConfig(quiet=False)
        for i, law in enumerate(LAWS):
            setups.append(LawSetup(_config(n, law, (0.05, 0.0, 0.012)[i % 3]),
                                   anti_windup=aw, rest=rest))
    return setups


def _stream(rng, n, steps):
    """
    Yield (event, q, dt, q_d, dq_d, ddq_d) of a random open-loop stream.

    Phases of 20-120 steps: a moving reference (noise of a few counts), a reference at rest
    (the position wandering by counts, or standing still), stuck joints (standing outside
    the band, now and then one count further), saturation (one joint 0.3 rad off); in the
    phases at rest a joint may go on moving. One step in ten has another interval. Events:
    'switch' the setup (one step in a hundred), 'reset' the controllers (every 500 steps).
    """
    amp, w = rng.uniform(0.01, 0.2, n), rng.uniform(1.0, 6.0, n)
    q_d, dq_d, ddq_d, q = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    t, left, phase = 0.0, 0, 'move'
    resting = np.zeros(n, dtype=bool)
    offset = np.zeros(n)
    for k in range(steps):
        if left == 0:
            phase = str(rng.choice(['move', 'rest', 'stuck', 'saturate']))
            left = int(rng.integers(20, 120))
            resting[:] = phase in ('rest', 'stuck')
            if resting.all() and n > 1 and rng.random() < 0.3:
                resting[rng.integers(n)] = False
            offset = COUNT * rng.choice([-5.0, -4.0, 3.0, 6.0], n)
            hot = int(rng.integers(n))
        left -= 1
        dt = 0.002 if rng.random() < 0.9 else float(rng.uniform(0.0005, 0.006))
        t += dt
        for j in range(n):
            if resting[j]:
                if dq_d[j] != 0.0 or ddq_d[j] != 0.0:   # the joint stops here
                    q_d[j] = -0.0 if rng.random() < 0.2 else q_d[j]
                dq_d[j] = rng.choice([0.0, -0.0])
                ddq_d[j] = rng.choice([0.0, -0.0])
                if phase == 'stuck':
                    if rng.random() < 0.04:
                        offset[j] += COUNT * np.sign(offset[j])
                    q[j] = q_d[j] + offset[j]
                elif rng.random() < 0.4:
                    q[j] = q_d[j] + COUNT * float(rng.integers(-4, 5))
            else:
                q_d[j] = amp[j] * math.sin(w[j] * t)
                dq_d[j] = amp[j] * w[j] * math.cos(w[j] * t)
                ddq_d[j] = -amp[j] * w[j] * w[j] * math.sin(w[j] * t)
                q[j] = q_d[j] + COUNT * round(rng.normal() * 2.0)
                if phase == 'saturate' and j == hot:
                    q[j] -= 0.3
        event = 'reset' if k % 500 == 499 else 'switch' if rng.random() < 0.01 else None
        yield event, q.copy(), dt, q_d.copy(), dq_d.copy(), ddq_d.copy()


def _written(core):
    """Return by name everything a step writes, the arrays' values as float.hex."""
    sig, pull = core._signals, core._pull
    arrays = {'outputs': sig._outputs, 'state': sig._state, 'rest': sig._rest,
              'parts': core._parts, 'saturated': core.saturated, 'memory': core._memory,
              'c': core._c, 'c_old': core._c_old, 'still': pull._still, 'added': pull._added,
              'pulled': pull._pulled, 'spent': pull._spent, 'active': pull._active,
              'sign': pull._sign, 'toward': pull._toward}
    out = {name: [float(x).hex() for x in a.ravel().tolist()] for name, a in arrays.items()}
    out.update(dt1=float(sig._dt1).hex(), fresh=sig._fresh, clear=pull._clear,
               fade_from=core._fade_from, fade_elapsed=float(core._fade_elapsed).hex(),
               active_setup=core._active)
    return out


def _assert_same(fast, slow, k):
    a, b = _written(fast), _written(slow)
    for name in a:
        assert a[name] == b[name], (k, name)


def _run(monkeypatch, n, mode, seed, steps=1500):
    """Step a C and a Python controller through a stream; return the C steps and coverage."""
    setups = _setups(n, mode)
    rng = np.random.default_rng(seed)
    fast, slow = _pair(monkeypatch, setups[0])
    for core in (fast, slow):
        core.reset(np.zeros(n), np.ones(n))
    seen = Counter()
    for k, (event, q, dt, q_d, dq_d, ddq_d) in enumerate(_stream(rng, n, steps)):
        if event == 'switch':   # the next setup: the next law
            seen['switch'] += 1
            fast.setup = slow.setup = setups[seen['switch'] % len(setups)]
        elif event == 'reset':
            tau0 = rng.normal(size=n)
            dq0 = 0.1 * rng.normal(size=n) if rng.random() < 0.5 else None
            for core in (fast, slow):
                core.reset(q, tau0, dq0, 0.002)
            seen['reset'] += 1
        excess = slow._excess.copy()
        was = slow._signals.at_rest.copy()
        added, pulled = slow._pull.added.copy(), slow._pull._pulled.copy()
        effort = fast.step(q, dt, q_d, dq_d, ddq_d)
        slow.step(q, dt, q_d, dq_d, ddq_d)
        assert effort is fast.effort
        _assert_same(fast, slow, k)
        rest = slow._signals.at_rest
        seen['fade'] += slow._fade_from is not None
        seen['saturated'] += bool(slow.saturated.any())
        seen['enter'] += bool((rest & ~was).any())
        seen['leave'] += bool((was & ~rest).any())
        seen['pull'] += bool((slow._pull._pulled > pulled).any())
        seen['lift'] += bool((slow._pull.added > added).any())
        seen['spent'] += bool(slow._pull._spent.any())
        seen['windup'] += bool(slow.setup.anti_windup and (excess * slow.e > 0.0).any())
        seen['unequal'] += dt != 0.002
    return fast._native.laws, seen


@needs_extension
@pytest.mark.parametrize('mode', sorted(MODES))
@pytest.mark.parametrize('n', [1, 2, 3])
def test_the_c_step_equals_the_python_step_bit_for_bit(monkeypatch, n, mode):
    laws, seen = _run(monkeypatch, n, mode, seed=100 * n + sorted(MODES).index(mode))
    assert set(laws) == set(LAWS), laws   # every law by the C step
    for branch in ('fade', 'saturated', 'reset', 'unequal'):
        assert seen[branch], (branch, seen)
    quiet = any(q for q, _ in MODES[mode])
    for branch in ('enter', 'leave', 'pull', 'spent'):
        assert bool(seen[branch]) == quiet, (branch, seen)
    if any(aw for _, aw in MODES[mode]):
        assert seen['windup'], seen


#: Inputs beside a few counts: zeros, nans, infs, overflows, subnormals, the band's edges.
SPECIAL = (0.0, -0.0, math.nan, math.inf, -math.inf, 1e308, -1e308, 5e-324, -5e-324,
           DEADBAND, -DEADBAND)


@needs_extension
@pytest.mark.parametrize('n', [1, 3])
def test_nan_inf_and_signed_zeros_give_the_python_bits(monkeypatch, n):
    rng = np.random.default_rng(7 + n)
    seen = Counter()
    for setup in _setups(n, 'mixed'):
        fast, slow = _pair(monkeypatch, setup)
        for k in range(120):
            if k % 12 == 0:   # a nan or an inf stays in the state: start afresh
                for core in (fast, slow):
                    core.reset(np.zeros(n), np.full(n, -0.0))
            inputs = [COUNT * rng.integers(-4, 5, n).astype(float) for _ in range(4)]
            for x in inputs:
                for j in range(n):
                    if rng.random() < 0.15:
                        x[j] = rng.choice(SPECIAL)
            seen['edge'] += any(abs(d - x) == DEADBAND for d, x in
                                zip(inputs[1].tolist(), inputs[0].tolist()))
            q, q_d, dq_d, ddq_d = inputs
            dt = float(rng.choice([0.002, 0.0031, 5e-324, 1e300]))
            fast.step(q, dt, q_d, dq_d, ddq_d)
            slow.step(q, dt, q_d, dq_d, ddq_d)
            _assert_same(fast, slow, k)
            parts = slow._parts
            seen['nan'] += bool(np.isnan(slow.effort).any())
            seen['inf'] += bool(np.isinf(slow.effort_unsaturated).any())
            seen['-0.0'] += bool((np.signbit(parts) & (parts == 0.0)).any())
        assert sum(fast._native.laws.values()) > 0
    assert seen['nan'] and seen['inf'] and seen['-0.0'] and seen['edge'], seen


@needs_extension
def test_inputs_that_are_no_float64_arrays_take_the_python_step(monkeypatch):
    # Lists, tuples, other dtypes and byte orders take the Python step of the same
    # controller; strided float64 views the C step. Both give the Python code's bits.
    forms = [lambda a: a, list, tuple, lambda a: a.astype(np.float32),
             lambda a: a.astype('>f8'), lambda a: np.repeat(a, 2)[::2],
             lambda a: np.round(a * 1e5).astype(np.int64)]
    setups = _setups(3, 'quiet_aw')
    fast, slow = _pair(monkeypatch, setups[3])
    for core in (fast, slow):
        core.reset(np.zeros(3))
    rng = np.random.default_rng(3)
    for k, (_, q, dt, q_d, dq_d, ddq_d) in enumerate(_stream(rng, 3, 700)):
        form = forms[k % len(forms)] if k % 3 else forms[0]
        args = [form(x) for x in (q, q_d, dq_d, ddq_d)]
        fast.step(args[0], dt, *args[1:])
        slow.step(args[0], dt, *args[1:])
        _assert_same(fast, slow, k)
    c_steps = sum(fast._native.laws.values())
    assert 0 < c_steps < 700


@needs_extension
def test_the_c_step_refuses_what_it_cannot_do():
    seven = TdeController(_config(7, 'tdc'))
    assert seven._native is None   # above SCALAR_JOINTS: the numpy step
    with pytest.raises(ValueError):
        native.extension.Step3(seven)
    three = TdeController(_config(3, 'tdc'))
    z = np.zeros(3)
    with pytest.raises(ValueError):
        three._native.step(three.setup, z, 0.0, z, z, z)   # dt <= 0: the numpy step's
    with pytest.raises(ValueError):   # a setup of other joints
        three._native.step(LawSetup(_config(2, 'tdc')), z, 0.002, z, z, z)
    assert three.step(z, 0.002, z, z, z) is three.effort   # and the next step works


def test_the_python_path_when_the_extension_is_switched_off(monkeypatch):
    monkeypatch.setattr(native, 'enabled', False)
    assert native.step3() is None
    core = TdeController(_config(3, 'tde_fuzzy'))
    assert core._native is None
    core.reset(np.zeros(3), np.ones(3))
    z = np.zeros(3)
    np.testing.assert_array_equal(core.step(z, 0.002, z, z, z), np.ones(3))


def test_the_environment_variable_forces_the_python_path():
    code = ('from tde_fuzzy_controller.core import native, ControllerConfig, TdeController; '
            'print(native.step3() is None, TdeController(ControllerConfig())._native is None)')
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         env={**os.environ, native.PURE_PYTHON_ENV: '1'}, check=True)
    assert out.stdout.split() == ['True', 'True']


@pytest.mark.node  # the tier that runs against the colcon build (see the module docstring)
def test_the_build_uses_the_extension():
    assert native.extension is not None, 'tde_fuzzy_controller.core._step3 is not built'
    if os.environ.get(native.PURE_PYTHON_ENV, '0') in ('', '0'):
        assert native.step3() is native.extension
        assert TdeController(ControllerConfig())._native is not None
