"""
Whole runs give the bits of the code before the step on floats (signals.SCALAR_JOINTS).

The control step of up to 3 joints runs on Python floats, that of more joints on numpy;
both must give what the numpy-only step gave, to the last bit (the README's tables are
reproduced by ``make demo`` to the last digit). The hashes below are the SHA-256 of the
runs' arrays as computed by :func:`_digest`, recorded with the code of commit cf56870
(before the split: the numpy step for every n) on this project's machine (numpy 2.4.6,
x86-64, AVX-512): with that commit's tde_fuzzy_controller first on PYTHONPATH, ``python -c
'import test_bit_identical as t; t.record()'`` in this directory printed them. They cover
the paper's protocol for every law (the paper's s at rest, anti-windup on) and variants
that saturate; the hold reference with two moves (the quiet hold; TDE-Fuzzy's run breaks
away with the pull: 193 steps with a lift), with anti-windup off and saturating, and
without the quiet hold; the 7-joint iiwa (the numpy path); and open-loop streams that
switch the law every 150 steps (cross-fades), at rest and moving, saturating, for 3 and 7
joints with the quiet hold and anti-windup on and off. A second test compares the two paths
with each other on random streams, bit for bit (signed zeros included).

The step on floats is tde_fuzzy_controller's C extension where it is built (the node tier,
against the colcon build: asserted below), its Python code in the unit tier (the sources).
"""

import hashlib
import os
import sys

import numpy as np
import pytest

from tde_experiments.in_process import (Command, controller_values, PERIOD_NS,
                                        run_parameters, run_protocol)
from tde_fuzzy_controller.core import native
from tde_fuzzy_controller.core.config import ControllerConfig
from tde_fuzzy_controller.core.joint_trajectory import NS, TrajectoryPoint
from tde_fuzzy_controller.core.laws import LawSetup, TdeController
from tde_fuzzy_controller.core.rest import RestConfig

LAWS = ('tdc', 'tde_ivf', 'tde_tsm', 'tde_fuzzy')

MOVES = [Command(100 * PERIOD_NS, [TrajectoryPoint([0.5, 0.8, -0.2], 2 * NS)]),
         Command(1400 * PERIOD_NS, [TrajectoryPoint([0.0, 0.0, 0.0], 2 * NS)])]

EXPECTED = {
    'protocol/tdc': '1dbcdcd2d6f1f3540d4c00b774a2dcdbc4b53e6645a0ffebdb5872ad5a81c600',
    'protocol/tde_ivf': 'a963a5bfc3cd40a85dbdf65011178210cff48e76ae7e8789648b0a950638651f',
    'protocol/tde_tsm': '49aa130f896b08e8b64c1cb365b08f8be654a9badf3b51b5abea6d918eef4026',
    'protocol/tde_fuzzy': 'cb8c0c3bcd9960db488274c7be78c8ff9b07f1b74514601c7dad47a872b7a2de',
    'protocol/tde_tsm/sat': '6268a51b6feea66c5ccf3db59155436ad7f8372a885d4b87cedab9a435e3787d',
    'protocol/tde_fuzzy/kp': 'f2f96ef7d13bd191a360ae9b7f9acc2d2e9a9fafa10774a453485d5ae430e320',
    'hold/tdc': '36a5ec7d12653243d6e38bdf80e4b4ee3e22708ebb693fffa9726bca872bb083',
    'hold/tde_ivf': '5ab278fddd1b89575d8a834a83a607d77fcdec632ad7bf1653e8735e48826346',
    'hold/tde_tsm': '767f090d537fb6c009bcf5cdd0280281280fa2504ae6dec8f619f91e401ad5ad',
    'hold/tde_fuzzy': '8bdb91f9fa8292d460dfb0bde00e4f67cdb0bd1932c34bcd003ae2d44fcfcdfd',
    'hold/tde_ivf/nowindup': '5ab278fddd1b89575d8a834a83a607d77fcdec632ad7bf1653e8735e48826346',
    'hold/tde_tsm/sat/aw1': '42cce04925e69da7f5f76c7956f5201132437622887b4c87494511239c2b75ec',
    'hold/tde_tsm/sat/aw0': '56d32bc12b2da4ae0f6a6ab674009103d2ea01c3d19407d82aa51659e83ec6d2',
    'hold/tde_fuzzy/noquiet': 'dac9b67fd40f67910d6d151ab5b107d7696d22c9f00b72f64e6f6431b910ccea',
    'switching/n3/quiet1/aw1': 'e0e84ccdd49c6d8d1a7681596e70a1cb029b04bc6c071e63a12caec3718c8ac1',
    'switching/n3/quiet1/aw0': 'e390ff7b8e69b18c5ee26fda4422362f04c472254f99e918dc7114b7fe59a2fa',
    'switching/n3/quiet0/aw1': 'ba32ae9f5e1c3955a4f8c764e8678d8d160ec7281ddedf5a54e61845a0594605',
    'switching/n3/quiet0/aw0': '11018992e5304e88ce9dc7e4602157c1d8fe95212290933f52e4677bd0d59130',
    'switching/n7/quiet1/aw1': '9daff9a352dc8c34ba9e5914a0f58fb3e4a0cef386b707a90e34b3aeece37532',
    'switching/n7/quiet1/aw0': '1987c0a49def4b14aa947d54155e221ac4f0d0a505219ea37a76bcc19542fa48',
    'switching/n7/quiet0/aw1': '56eef70f6b22e896b0df85bc9e9f5755ef206e4d3428913fe9193ed1dcddb7f9',
    'switching/n7/quiet0/aw0': '0942750c807da7aec7abd7370dd295c0a4d7e8432fef2063dcfdc5f7ea8bd1e7',
    'iiwa/tdc': 'c5ac404c26026468286c456c4a326bc7d4886a8b297c60250f741e2a5e7ebcd9',
    'iiwa/tde_tsm': '06f977a973ab0a5832aa1d8fee024a2954c166e3f8a260780693479f4da63c0f',
    'iiwa/tde_fuzzy': '3f1e5f7dd68448708065666098194ddf4be8c35e3a17a4b580c23d6b8a7fdc8b',
}


def _digest(*arrays) -> str:
    """Return the SHA-256 of the arrays' dtypes, shapes and bytes."""
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str(a.dtype).encode())
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _protocol(law, duration=8.0, **config):
    """Return the digest of ``duration`` s of the paper's protocol (run_protocol), ``config``."""
    r = run_protocol(law, config=ControllerConfig(law=law, **config), duration=duration)
    return _digest(r.q, r.q_true, r.effort, r.s, r.injection, r.compensator,
                   np.array([r.saturated_steps]))


def _run_digest(r):
    """Return the digest of an InProcessRun."""
    return _digest(r.t, r.position_desired, r.position_true, r.effort, r.position_error,
                   r.sliding_variable, np.array([r.saturated_steps]))


def _hold(law, **overrides):
    """Return the digest of 4 s of reference hold with MOVES (run_parameters), the AT2."""
    values = controller_values({'law': law, 'reference': 'hold', **overrides})
    return _run_digest(run_parameters(values, 4.0, MOVES))


def _iiwa(law):
    """Return the digest of 2.5 s of the iiwa preset (7 joints), out and back on hold."""
    from puma_sim_bridge.robots import robot_defaults
    from tde_experiments.harness import controller_param_files
    from tde_experiments.in_process import simulated_robot, simulator_values
    from tde_experiments.params_file import read_params_file
    robot = simulated_robot(simulator_values({'robot': 'kuka_iiwa',
                                              **robot_defaults('kuka_iiwa')}))
    preset = read_params_file(controller_param_files('kuka_iiwa')[1])
    q0 = list(robot.values['initial_positions'])
    far = [x + 0.2 * (-1) ** i for i, x in enumerate(q0)]
    moves = [Command(50 * PERIOD_NS, [TrajectoryPoint(far, 1 * NS)]),
             Command(700 * PERIOD_NS, [TrajectoryPoint(q0, 1 * NS)])]
    values = controller_values({**preset, 'law': law, 'reference': 'hold'})
    return _run_digest(run_parameters(values, 2.5, moves, robot=robot))


def _switching_rows(n, quiet, anti_windup, numpy_path=False, seed=5, steps=1500):
    """
    Step an open-loop stream, the law switched every 150 steps; return every output per step.

    Phases of 100 steps: a moving reference, at rest, at rest with a step on joint 0;
    quantized noise on and off every 40 steps, the last joint 0.2 rad off for 20 of every 50
    steps (saturation), and a late sample every 97 steps. ``numpy_path``: force the numpy
    step whatever n.
    """
    joints = tuple(f'j{i}' for i in range(n))
    d = ControllerConfig()

    def per_joint(values):
        return tuple(values[i % 3] for i in range(n))

    def config(law):
        return ControllerConfig(joints=joints, law=law, kp=per_joint(d.kp), kd=per_joint(d.kd),
                                m_bar=per_joint(d.m_bar),
                                effort_limits=per_joint((20.0, 20.0, 10.0)), k=per_joint(d.k),
                                gamma=per_joint(d.gamma))
    rest = RestConfig(quiet=True, deadband=(1e-4,) * n) if quiet else RestConfig(quiet=False)
    setups = [LawSetup(config(law), anti_windup=anti_windup, rest=rest) for law in LAWS]
    core = TdeController(setups[0])
    if numpy_path:
        core._signals._scalar = False
    core.reset(np.zeros(n), np.full(n, 1.0))
    rng = np.random.default_rng(seed)
    qd, dqd, ddqd = np.zeros(n), np.zeros(n), np.zeros(n)
    w = np.arange(1.0, n + 1.0)
    out = []
    for k in range(steps):
        if k % 150 == 75:
            core.setup = setups[(k // 150 + 1) % 4]
        phase = (k // 100) % 3
        t = k * 0.002
        if phase == 0:
            qd[:] = 0.05 * np.sin(t * w)
            dqd[:] = 0.05 * w * np.cos(t * w)
            ddqd[:] = -0.05 * w * w * np.sin(t * w)
        else:
            dqd[:] = 0.0
            ddqd[:] = 0.0
            if phase == 2:
                qd[0] = 0.3
        q = qd + 1e-4 * np.round(rng.normal(size=n) * 3) * ((k // 40) % 2 == 0)
        q[0] += 3e-4 * (phase == 2)
        if k % 50 < 20:
            q[-1] = q[-1] - 0.2
        dt = 0.002 if k % 97 else 0.0031
        core.step(q, dt, qd, dqd, ddqd)
        out.append(np.concatenate([core.effort, core.effort_unsaturated, core.s, core.e,
                                   core.de, core.dq, core.ddq_prev, core.tde, core.injection,
                                   core.compensator, core.saturated.astype(float),
                                   core._pull.added, core._signals.integral]))
    return np.array(out)


def _cases():
    """Yield (name, function returning the digest) of every recorded run."""
    for law in LAWS:
        yield f'protocol/{law}', lambda law=law: _protocol(law)
    yield 'protocol/tde_tsm/sat', lambda: _protocol(
        'tde_tsm', effort_limits=(30.0, 30.0, 15.0), k=(30.0, 30.0, 30.0))
    yield 'protocol/tde_fuzzy/kp', lambda: _protocol(
        'tde_fuzzy', kp=(150.0, 80.0, 120.0), effort_limits=(40.0, 60.0, 20.0))
    for law in LAWS:
        yield f'hold/{law}', lambda law=law: _hold(law)
    yield 'hold/tde_ivf/nowindup', lambda: _hold('tde_ivf', anti_windup=False)
    for aw in (True, False):
        yield f'hold/tde_tsm/sat/aw{int(aw)}', lambda aw=aw: _hold(
            'tde_tsm', anti_windup=aw, effort_limits=[40.0, 40.0, 8.0])
    yield 'hold/tde_fuzzy/noquiet', lambda: _hold('tde_fuzzy', **{'rest.quiet': False})
    for n in (3, 7):
        for quiet in (True, False):
            for aw in (True, False):
                yield (f'switching/n{n}/quiet{int(quiet)}/aw{int(aw)}',
                       lambda n=n, quiet=quiet, aw=aw: _digest(_switching_rows(n, quiet, aw)))
    for law in ('tdc', 'tde_tsm', 'tde_fuzzy'):
        yield f'iiwa/{law}', lambda law=law: _iiwa(law)


CASES = dict(_cases())


def record() -> None:
    """Print the digest of every case (how EXPECTED was made, with the code before)."""
    for name, digest in CASES.items():
        print(f'    {name!r}: {digest()!r},', file=sys.stdout, flush=True)


@pytest.mark.node  # against the colcon build: the runs take the C step
def test_the_runs_take_the_c_step(monkeypatch):
    assert native.extension is not None, 'tde_fuzzy_controller.core._step3 is not built'
    if os.environ.get(native.PURE_PYTHON_ENV, '0') not in ('', '0'):
        # Forced off: no controller takes it.
        assert not native.enabled and native.step3() is None
        assert TdeController(ControllerConfig())._native is None     # noqa: SLF001
        return

    def python_step(*args):
        raise AssertionError('the Python step on floats ran')
    # Runs without a setup change: every step is the C step.
    monkeypatch.setattr(TdeController, '_step_values', python_step)
    _protocol('tde_fuzzy', duration=0.5)
    values = controller_values({'law': 'tde_fuzzy', 'reference': 'hold'})
    run_parameters(values, 0.5, MOVES[:1])


def test_every_case_is_recorded():
    assert set(CASES) == set(EXPECTED)


@pytest.mark.parametrize('name', [
    # The presets are found through the ament index: the node tier.
    pytest.param(name, marks=pytest.mark.node) if name.startswith('iiwa/') else name
    for name in EXPECTED])
def test_a_run_gives_the_bits_of_the_numpy_only_step(name):
    assert CASES[name]() == EXPECTED[name]


@pytest.mark.parametrize('seed', [1, 2, 3])
@pytest.mark.parametrize('quiet,anti_windup', [(True, True), (True, False), (False, True)])
def test_the_float_step_equals_the_numpy_step_to_the_bit(seed, quiet, anti_windup):
    for n in (1, 2, 3):
        floats = _switching_rows(n, quiet, anti_windup, seed=seed, steps=900)
        numpy = _switching_rows(n, quiet, anti_windup, numpy_path=True, seed=seed, steps=900)
        # As integers: signed zeros and NaNs compare by their bits.
        np.testing.assert_array_equal(floats.view(np.uint64), numpy.view(np.uint64))
