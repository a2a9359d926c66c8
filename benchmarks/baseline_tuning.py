#!/usr/bin/env python3
"""
Tune the PID baseline (joint_trajectory_controller's effort PID) on the simulated AT2.

In process, without ROS: the PyBullet model with friction, 4 substeps of 0.5 ms per 2 ms
control period (zero-order hold), the quantized encoder, the paper's 20 s quintic protocol
(0 -> 30 -> 0 -> 45 -> 0 deg on every joint), the PID seeded with the holding torque.

The search (small and documented, every run printed):

- per joint the design inertia J is the largest diagonal of M(q) along the protocol, i.e.
  M_jj at q = 0 (arm stretched) with the 3 kg payload;
- for a natural frequency wn and damping ratio zeta: P = J wn^2, D = 2 zeta J wn, and the
  integral's corner at wn / rho: I = P wn / rho;
- grid: wn in 20 .. 120 rad/s, zeta in (0.7, 1.0), rho in (2, 4, 8); every candidate runs
  with the same (wn, zeta, rho) on all joints, with payload 3 kg and 0 kg;
- a candidate is admissible for a joint when, with both payloads, the run is stable (finite
  torques, |e| < 5 deg), never saturates, and its torque does not chatter more than TDC's
  on the same robot (RMS of the step-to-step torque change per joint, measured here too);
- and when its loop has the classical stability margins of a servo loop, gain margin >= 2
  (6 dB) and phase margin >= 45 deg, for every inertia the joint sees along the protocol
  (M_jj over the protocol's poses with 0 and 3 kg). The margins are those of the linearised joint
  J q'' = tau with the zero-order hold and the controller exactly as implemented (backward
  difference velocity, rectangle-rule integral), without friction (which only adds
  damping) or coupling. The simulator has nothing that limits the gains of a real arm
  (gear and link elasticity, amplifier and bus delays, sensor noise beyond quantization):
  without margins the search would end at the edge of discrete-time stability (the table
  shows what lower margins would buy);
- per joint the admissible candidate with the smallest maximum tracking error (measured
  error, max over both payloads) wins (ties: the smaller P). The combination is verified
  with both payloads; if it fails, the best common candidate is taken.

i_clamp is not searched: half the effort limit, which covers the torque the integrator has
to hold (gravity with 3 kg plus stiction: 34.5 N m on the shoulder, 13.6 N m on the elbow).

Run: tools/ws_env.sh python benchmarks/baseline_tuning.py   (about 2.5 minutes)
It imports tde_fuzzy_controller from the source tree, so no rebuild is needed.
"""

import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', 'src',
                                'tde_fuzzy_controller'))

from puma_sim_bridge.model import PumaModel, RobotParams  # noqa: E402
from tde_fuzzy_controller.core.baselines import (ComputedTorqueController, PidConfig,  # noqa: E402
                                                 PidEffortController)
from tde_fuzzy_controller.core.config import ControllerConfig  # noqa: E402
from tde_fuzzy_controller.core.laws import TdeController  # noqa: E402
from tde_fuzzy_controller.core.trajectory import ProfileConfig, QuinticProfile  # noqa: E402

PERIOD = 0.002
SUBSTEPS = 4
PAYLOADS = (3.0, 0.0)
UNSTABLE_DEG = 5.0
MIN_GAIN_MARGIN = 2.0
MIN_PHASE_MARGIN_DEG = 45.0
EFFORT_LIMITS = (76.0, 76.0, 38.0)
I_CLAMP = tuple(0.5 * x for x in EFFORT_LIMITS)
JOINTS = ('waist', 'shoulder', 'elbow')


def closed_loop(controller, payload, duration=20.0):
    """
    Run the protocol; return per-joint results (deg, N m) and a status.

    The run stops early when it goes unstable (|e| > UNSTABLE_DEG or a non-finite torque).
    """
    model = PumaModel(RobotParams(payload_mass=payload))
    model.reset()
    q0 = model.measured_position()
    controller.reset(q0, model.bias_torque())
    profile = QuinticProfile(ProfileConfig(), q0)
    q_d, dq_d, ddq_d = np.zeros(3), np.zeros(3), np.zeros(3)
    steps = int(round(duration / PERIOD)) + 1
    sq = np.zeros(3)
    worst = np.zeros(3)
    dtau_sq = np.zeros(3)
    last = None
    saturated = 0
    status = 'ok'
    k = 0
    for k in range(steps):
        q = model.measured_position()
        profile.sample(k * PERIOD, q_d, dq_d, ddq_d)
        tau = controller.step(q, PERIOD, q_d, dq_d, ddq_d)
        e = controller.e
        sq += e * e
        np.maximum(worst, np.abs(e), out=worst)
        if last is not None:
            dtau_sq += (tau - last) ** 2
        last = tau.copy()
        saturated += int(controller.saturated.any())
        if not np.all(np.isfinite(tau)) or worst.max() > math.radians(UNSTABLE_DEG):
            status = 'unstable'
            break
        model.advance(tau, SUBSTEPS)
    model.close()
    n = k + 1
    return {'rms': np.degrees(np.sqrt(sq / n)), 'max': np.degrees(worst),
            'chatter': np.sqrt(dtau_sq / max(n - 1, 1)), 'saturated': saturated,
            'status': status}


def inertia_range():
    """
    Return per joint the smallest and largest M_jj along the protocol, 0 and 3 kg.

    Every joint follows the same profile, so the poses are q = (a, a, a), a in 0..45 deg.
    """
    lo, hi = np.full(3, np.inf), np.zeros(3)
    for payload in PAYLOADS:
        model = PumaModel(RobotParams(payload_mass=payload))
        for a in np.radians(np.linspace(0.0, 45.0, 46)):
            m = np.diag(model.mass_matrix([a, a, a]))
            np.minimum(lo, m, out=lo)
            np.maximum(hi, m, out=hi)
        model.close()
    return lo, hi


def _characteristic(j, p, i, d, k):
    """Closed-loop characteristic polynomial of the sampled joint with loop gain x k."""
    t = PERIOD
    # Plant with zero-order hold: T^2 / (2 J) (z + 1) / (z - 1)^2. Controller as implemented:
    # P + D (1 - 1/z) / T + I T / (1 - 1/z) = [P z (z - 1) + D/T (z - 1)^2 + I T z^2] /
    # (z (z - 1)).
    den = np.polymul([1.0, 0.0], np.polymul([1.0, -1.0], [1.0, -2.0, 1.0]))
    num = p * np.array([1.0, -1.0, 0.0]) + d / t * np.array([1.0, -2.0, 1.0]) \
        + i * t * np.array([1.0, 0.0, 0.0])
    return np.polyadd(den, k * t * t / (2.0 * j) * np.polymul([1.0, 1.0], num))


def _stable(j, p, i, d, k):
    return float(np.max(np.abs(np.roots(_characteristic(j, p, i, d, k))))) < 1.0


def margins(j, p, i, d):
    """
    Return (gain margin, phase margin in deg) of the linearised sampled joint loop.

    The gain margin is the largest factor on the loop gain that keeps every closed-loop
    pole inside the unit circle (bisection on the characteristic polynomial; 0 if unstable
    as it is); the phase margin is read at the last gain crossover of the loop's frequency
    response.
    """
    if not _stable(j, p, i, d, 1.0):
        return 0.0, -180.0
    lo, hi = 1.0, 2.0
    while _stable(j, p, i, d, hi) and hi < 1e4:
        lo, hi = hi, 2.0 * hi
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        if _stable(j, p, i, d, mid):
            lo = mid
        else:
            hi = mid
    t = PERIOD
    w = np.logspace(0.0, math.log10(0.999 * math.pi / t), 20000)
    z = np.exp(1j * w * t)
    zi = 1.0 / z
    loop = (p + d * (1.0 - zi) / t + i * t / (1.0 - zi)) * t * t / (2.0 * j) * (z + 1.0) \
        / (z - 1.0) ** 2
    mag = np.abs(loop)
    cross = np.nonzero((mag[:-1] >= 1.0) & (mag[1:] < 1.0))[0]
    pm = float(np.degrees(np.angle(-loop[cross[-1]]))) if len(cross) else 180.0
    return lo, pm


def step_cost_us(controller, n=5000):
    """Return the median cost of one controller step, us (a moving arm's samples)."""
    controller.reset([0.0, 0.0, 0.0], [0.0, 20.0, 5.0])
    q_d, dq_d, ddq_d = np.zeros(3), np.zeros(3), np.zeros(3)
    samples = np.zeros(n)
    for k in range(n):
        q = 1e-3 * np.sin(0.01 * k) * np.array([1.0, 2.0, 3.0])
        q_d[:] = q + 1e-4
        t0 = time.perf_counter()
        controller.step(q, PERIOD, q_d, dq_d, ddq_d)
        samples[k] = (time.perf_counter() - t0) * 1e6
    return float(np.median(samples))


def gains(j, wn, zeta, rho):
    """Return (P, I, D) per joint for the design inertia ``j``."""
    p = j * wn ** 2
    return p, p * wn / rho, 2.0 * zeta * j * wn


def pid(p, i, d):
    """Build the baseline with the given gains and the fixed clamp."""
    return PidEffortController(PidConfig(p=tuple(float(x) for x in p),
                                         i=tuple(float(x) for x in i),
                                         d=tuple(float(x) for x in d), i_clamp=I_CLAMP,
                                         effort_limits=EFFORT_LIMITS))


def evaluate(p, i, d, duration):
    """Run the protocol with both payloads."""
    return [closed_loop(pid(p, i, d), m, duration) for m in PAYLOADS]


def worst_margins(p, i, d, j_range):
    """Return per joint the smallest gain and phase margins over the inertia range."""
    gm, pm = np.zeros(3), np.zeros(3)
    for k in range(3):
        inertias = np.linspace(j_range[0][k], j_range[1][k], 5)
        pairs = [margins(j, p[k], i[k], d[k]) for j in inertias]
        gm[k] = min(x[0] for x in pairs)
        pm[k] = min(x[1] for x in pairs)
    return gm, pm


def admissible(runs, chatter_bound, gm, pm):
    """Return per joint whether the candidate meets every criterion."""
    ok = (gm >= MIN_GAIN_MARGIN) & (pm >= MIN_PHASE_MARGIN_DEG)
    for r in runs:
        if r['status'] != 'ok' or r['saturated'] > 0:
            return np.zeros(3, dtype=bool)
        ok &= r['chatter'] <= chatter_bound
    return ok


def fmt(v, digits=4, width=None):
    """Format a per-joint vector."""
    w = digits + 4 if width is None else width
    return ' '.join(f'{x:{w}.{digits}f}' for x in v)


def main():
    """Run the search and print the table and the chosen gains."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--duration', type=float, default=20.0)
    parser.add_argument('--wn', type=float, nargs='+',
                        default=[20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0, 120.0])
    parser.add_argument('--zeta', type=float, nargs='+', default=[0.7, 1.0])
    parser.add_argument('--rho', type=float, nargs='+', default=[2.0, 4.0, 8.0])
    args = parser.parse_args()
    start = time.perf_counter()

    j_range = inertia_range()
    j = j_range[1]
    print(f'M_jj along the protocol (0 and 3 kg): min {fmt(j_range[0], 3)}, '
          f'max {fmt(j_range[1], 3)} kg m^2; design inertia J = max')
    tdc = [closed_loop(TdeController(ControllerConfig()), m, args.duration) for m in PAYLOADS]
    chatter_bound = np.maximum(tdc[0]['chatter'], tdc[1]['chatter'])
    for m, r in zip(PAYLOADS, tdc):
        print(f'TDC reference, payload {m:.0f} kg: RMS [deg] {fmt(r["rms"])}  '
              f'max [deg] {fmt(r["max"])}')
    print(f"chatter bound (TDC's RMS step-to-step torque change) [N m]: {fmt(chatter_bound)}")
    print(f'margins required: gain >= {MIN_GAIN_MARGIN}, phase >= {MIN_PHASE_MARGIN_DEG} deg')
    print()
    header = (f'{"wn":>4} {"zeta":>4} {"rho":>3} | {"max error 3 kg [deg]":^20} | '
              f'{"max error 0 kg [deg]":^20} | {"chatter [N m]":^14} | '
              f'{"gain margin":^14} | {"phase margin":^14} | {"sat":>3} | status ok?')
    print(header)
    print('-' * len(header))
    table = []
    for wn in args.wn:
        for zeta in args.zeta:
            for rho in args.rho:
                p, i, d = gains(j, wn, zeta, rho)
                gm, pm = worst_margins(p, i, d, j_range)
                runs = evaluate(p, i, d, args.duration)
                ok = admissible(runs, chatter_bound, gm, pm)
                worst = np.maximum(runs[0]['max'], runs[1]['max'])
                chatter = np.maximum(runs[0]['chatter'], runs[1]['chatter'])
                sat = runs[0]['saturated'] + runs[1]['saturated']
                status = '/'.join(r['status'] for r in runs)
                flags = ''.join('+' if x else '-' for x in ok)
                print(f'{wn:4.0f} {zeta:4.1f} {rho:3.0f} | {fmt(runs[0]["max"], 4, 6)} | '
                      f'{fmt(runs[1]["max"], 4, 6)} | {fmt(chatter, 2, 4)} | '
                      f'{fmt(gm, 1, 4)} | {fmt(pm, 0, 4)} | {sat:3d} | {status} {flags}',
                      flush=True)
                table.append(((wn, zeta, rho), p, i, d, worst, ok))

    # Per joint: the admissible candidate with the smallest max error (ties: smaller P).
    chosen = []
    for k in range(3):
        cands = [row for row in table if row[5][k]]
        if not cands:
            raise SystemExit(f'no admissible candidate for {JOINTS[k]}')
        chosen.append(min(cands, key=lambda row: (round(float(row[4][k]), 5), row[1][k])))
    p = np.array([chosen[k][1][k] for k in range(3)])
    i = np.array([chosen[k][2][k] for k in range(3)])
    d = np.array([chosen[k][3][k] for k in range(3)])
    print()
    for k in range(3):
        wn, zeta, rho = chosen[k][0]
        print(f'{JOINTS[k]:9s} wn = {wn:5.1f} rad/s  zeta = {zeta:3.1f}  rho = {rho:3.1f}  '
              f'max error {chosen[k][4][k]:.4f} deg')
    p, i, d = np.round(p, 1), np.round(i, 1), np.round(d, 2)
    gm, pm = worst_margins(p, i, d, j_range)
    runs = evaluate(p, i, d, args.duration)
    if not admissible(runs, chatter_bound, gm, pm).all():
        print('the per-joint combination fails a criterion in the verification run; '
              'taking the best common candidate')
        common = [row for row in table if row[5].all()]
        _, p, i, d, _, _ = min(common, key=lambda row: (round(float(row[4].max()), 5),
                                                        float(row[1][0])))
        p, i, d = np.round(p, 1), np.round(i, 1), np.round(d, 2)
        gm, pm = worst_margins(p, i, d, j_range)
        runs = evaluate(p, i, d, args.duration)
    print('\nverification with the chosen (rounded) gains:')
    for m, r in zip(PAYLOADS, runs):
        print(f'  payload {m:.0f} kg: RMS [deg] {fmt(r["rms"])}  max [deg] {fmt(r["max"])}  '
              f'chatter [N m] {fmt(r["chatter"], 2)}  saturated steps {r["saturated"]}  '
              f'{r["status"]}')
    print(f'  gain margin {fmt(gm, 2)}  phase margin [deg] {fmt(pm, 1)}')
    print('\nchosen gains (PidConfig fields, waist / shoulder / elbow):')
    print(f"    'p': {tuple(float(x) for x in p)},")
    print(f"    'i': {tuple(float(x) for x in i)},")
    print(f"    'd': {tuple(float(x) for x in d)},")
    print(f"    'i_clamp': {I_CLAMP},")
    ctc = ComputedTorqueController()
    print(f'\nstep cost, median [us]: PID {step_cost_us(pid(p, i, d)):.1f}, '
          f'computed torque {step_cost_us(ctc):.1f}, '
          f'TDC {step_cost_us(TdeController(ControllerConfig())):.1f}')
    ctc.close()
    print(f'\nwall time {time.perf_counter() - start:.0f} s')


if __name__ == '__main__':
    main()
