"""
``bench``: measure the controller and the closed loop on this machine; print and write JSON.

Sections (all by default, or those named with ``--sections``):

machine
    How often this machine stops a busy loop for more than 0.5 / 1 / 2 ms: the floor under
    every real-time figure below.
realtime
    Simulator paced by the wall clock at 500 Hz and controller on this host, as separate
    processes and composed in one, one after the other, for ``--realtime-duration`` s each:
    command rate, state-to-command latency (p50, p99, max), late commands, CPU of each
    process, the controller's compute time.
two_hosts
    The same with the two nodes in separate network namespaces joined by a veth pair (as
    on two computers; created and removed by the bench, needs root).
lockstep
    Side by side in one run: the 20 s protocol in lockstep over ROS, bare (only /clock
    observed) and monitored (every controller state and ground-truth message received by
    this process), each for separate processes and composed (one process); the round trip
    of two idle nodes in two processes and in one; the same loop in one process without
    ROS.
steps
    The controller step of every law for 3 joints: the core (reference + law), the node's
    compute time and its whole callback without DDS; one physics substep (at rest, moving,
    and inside one ``advance``).
scaling
    The same for n = 3, 6, 7 (the 7-DOF presets) and 12 joints on a generic state stream.
choices
    What the defaults were chosen by: the DDS round-trip floor of two idle processes for
    each executor, publication mode and reliability, and the bare lockstep loop for each
    executor and publication mode (CPU per step of each process), and composed for each
    executor of the composed process (events, single_threaded, multi_threaded).
tuning
    Live tuning against the loop: a ``fis.input.Zero`` change every 50 ms, for the
    interpreter's default switch interval (5 ms) and the nodes' own (0.2 ms): in this
    process, how long a 500 Hz control thread running the node's step was blocked waiting
    for the interpreter, in the steps during a change and in the others; in real time
    over ROS (separate and composed), the gaps between commands for 6 s without changes
    and 6 s with (``bench.tuning``).
tune
    The tuner's throughput: the same random search (``--tune-trials`` trials of
    ``--tune-duration`` s of the protocol, TDE-Fuzzy) on 1 and on 2 local worker processes:
    wall time, trials per second, the speed-up, and whether both gave the same rows.
faults (only when named)
    The fault-injection scenarios of the README's Faults table in lockstep
    (``tde_experiments.faults.scenarios``): peak error, recovery time, HOLDING and FAULT
    states of each (``make faults-report``; ``test/test_fault_injection.py`` pins them).
soak (only when named)
    ``--soak-duration`` s (default 600) in real time: resident memory of both processes
    over time and the late commands of every 1 s window (bursts).

Nothing is asserted: on a shared machine timing is a measurement, not a test.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import time

import numpy as np

from tde_experiments.bench.realtime import machine_stalls, measure_realtime, two_hosts
from tde_experiments.bench.steps import (in_process_loop, law_step_us, node_step_us,
                                         percentiles_us,
                                         substep_us)

__all__ = ['lockstep_throughput', 'main']

SECTIONS = ('machine', 'realtime', 'two_hosts', 'lockstep', 'steps', 'scaling', 'choices',
            'tuning', 'tune', 'faults', 'soak')
DEFAULT_SECTIONS = SECTIONS[:-2]  # faults and soak only when named
LAWS = ('tdc', 'tde_ivf', 'tde_tsm', 'tde_fuzzy')


def bare_lockstep(law: str = 'tde_fuzzy', duration: float = 20.0, *,
                  executor: str | None = None, env: dict | None = None,
                  processes: str = 'separate', composed_executor: str | None = None) -> dict:
    """
    Run the protocol in lockstep over DDS with nothing observed per step; return timing.

    The simulator pauses at ``duration`` (its ``pause_at``: exactly after duration * rate
    steps) and says so on ``/puma_sim/paused``, the one message this process receives: no
    reader of /clock, the controller state or the ground truth, so none is published. (A
    reader of /clock in this process, as this bench had before, costs the simulator a
    cross-process publish a step: 4.05x instead of 5.5-6.6x composed, measured.) The wall
    time runs from the start call to the pause. ``executor`` sets both nodes' executor;
    ``env`` is added to both processes; ``processes`` is the harness's (composed or
    separate), ``composed_executor`` the composed process's executor.
    """
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import Bool

    from tde_experiments.bench.realtime import process_cpu
    from tde_experiments.harness import ClosedLoop, simulator_rate
    cpu: dict = {}
    wall: dict = {}
    params = {'executor': executor} if executor else {}

    def on_paused(msg) -> None:
        if msg.data and 'end' not in wall:
            wall['end'] = time.monotonic()
            cpu['end'] = process_cpu(loop)

    def done() -> bool:
        if 'start' not in cpu and loop.start_call_wall is not None:
            cpu['start'] = process_cpu(loop)
        return 'end' in wall

    loop = ClosedLoop(law, node_name='bench_lockstep',
                      sim_params={**params, 'pause_at': float(duration)},
                      controller_params=params or None, env=env, processes=processes,
                      executor=composed_executor)
    with loop:
        sub = loop.node.create_subscription(
            Bool, '/puma_sim/paused', on_paused,
            QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        loop.run(done, lambda: sub.get_publisher_count() > 0, 600.0, f'{duration} s')
    seconds = wall['end'] - loop.start_call_wall
    steps = round(duration * simulator_rate(params))
    return {'wall_time_s': seconds, 'real_time_factor': duration / seconds, 'steps': steps,
            'us_per_step': 1e6 * seconds / steps,
            'cpu_us_per_step': {name: 1e6 * (cpu['end'][name] - cpu['start'][name]) / steps
                                for name in cpu['start']},
            'executor': executor or 'default', 'env': env or {}, 'processes': processes,
            'composed_executor': composed_executor or 'default'}


def monitored_lockstep(law: str = 'tde_fuzzy', duration: float = 20.0,
                       processes: str = 'separate') -> dict:
    """Run the protocol with every state and ground truth received here; return timing."""
    from tde_experiments.harness import run_closed_loop
    run = run_closed_loop(law, duration, processes=processes)
    return {'wall_time_s': run.wall_time, 'real_time_factor': run.real_time_factor,
            'steps': len(run.t), 'us_per_step': 1e6 * run.wall_time / len(run.t),
            'controller_compute_us': percentiles_us(run.compute_time * 1e6),
            'max_error_deg': run.max_error_deg().tolist(), 'processes': processes,
            'effort': run.effort}


def lockstep_throughput(law: str = 'tde_fuzzy', duration: float = 20.0) -> dict:
    """
    Run the protocol in lockstep, separate and composed, bare and monitored, interleaved.

    Bare: see :func:`bare_lockstep`. Monitored: every ControllerState and GroundTruth is
    received and kept by this process, as the experiment and the system tests do. The
    four runs alternate separate and composed so that a change of the machine's load
    during the section falls on both alike.
    """
    out: dict = {'law': law, 'duration_s': duration}
    for processes in ('separate', 'composed'):
        out[f'bare_{processes}'] = bare_lockstep(law, duration, processes=processes)
    for processes in ('separate', 'composed'):
        out[f'monitored_{processes}'] = monitored_lockstep(law, duration, processes)
    a, b = (out[f'monitored_{p}'].pop('effort') for p in ('separate', 'composed'))
    n = min(len(a), len(b))
    out['monitored_identical_torques'] = bool(n > 0 and np.array_equal(a[:n], b[:n]))
    # The names of earlier bench files (separate processes).
    out['bare'], out['monitored'] = out['bare_separate'], out['monitored_separate']
    return out


def _blocked(b: dict) -> str:
    """Return a blocked-time summary of control steps (control_waits) as text."""
    if not b['steps']:
        return f'{"no steps":<40}'
    return (f'{b["steps"]:4d} steps, p99 {b["p99"]:.2f}, max {b["max"]:5.2f}, '
            f'{b["over_0.5ms"]:3d} > 0.5')


def _cost(x: dict) -> str:
    """Return what a change cost the control thread (control_waits), median / p99 / max."""
    c = x['cost_per_change_ms']
    return f'{c["median"]:.2f} / {c["p99"]:.2f} / {c["max"]:.2f} ms' if x['changes'] else '-'


def _change_ms(x: dict) -> str:
    """Return a change's wall time in the tuning thread, median / max ms, as text."""
    c = x.get('change_wall_ms') or {}
    return f'{c["median"]:.2f} / {c["max"]:.2f} ms' if c else '-'


def _print_realtime(title: str, r: dict) -> None:
    lat, pub, ct = r['latency_us'], r['publish_interval_us'], r['controller_compute_us']
    cpu = ', '.join(f'{k} {v:.1f} %' for k, v in r['cpu_percent_of_one_core'].items())
    print(f'{title}: {r["duration_s"]:.1f} s, law {r["law"]}'
          f'{", SCHED_FIFO " + str(r["rt_priority"]) if r["rt_priority"] else ""}')
    print(f'    command rate {r["command_rate_hz"]:.2f} Hz (target 500 +- 0.5 %), steps '
          f'{r["step_rate_hz"]:.2f} Hz, {r["overruns"]} periods started late')
    print(f'    state -> command latency p50 {lat["p50"]:.0f} us, p99 {lat["p99"]:.0f} us, '
          f'max {lat["max"]:.0f} us (target p99 <= 1000 us)')
    print(f'    late commands {r["late"]} of {r["late"] + r["answered"]} = '
          f'{100 * r["late_fraction"]:.3f} % (target <= 0.1 %); {r["timeouts"]} periods at '
          f'zero torque (command_timeout)')
    print(f'    publish interval p99 {pub["p99"]:.0f} us, max {pub["max"]:.0f} us; CPU {cpu}')
    print(f'    controller compute p50 {ct["p50"]:.1f} us, p99 {ct["p99"]:.1f} us')
    if 'link' in r:
        v = r['link']['veth_sim_side']
        print(f'    link: {r["link"]["transport"]}; veth (sim side) rx {v["rx_packets"]} '
              f'packets / {v["rx_bytes"]} B, tx {v["tx_packets"]} / {v["tx_bytes"]} B')


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark sections; return the exit status."""
    parser = argparse.ArgumentParser(prog='bench', description=__doc__.splitlines()[1],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog='\n'.join(__doc__.splitlines()[3:]))
    parser.add_argument('--sections', default=','.join(DEFAULT_SECTIONS),
                        help=f'comma-separated subset of {",".join(SECTIONS)}')
    parser.add_argument('--law', default='tde_fuzzy', help='law of the closed-loop runs')
    parser.add_argument('--realtime-duration', type=float, default=60.0)
    parser.add_argument('--lockstep-duration', type=float, default=20.0)
    parser.add_argument('--soak-duration', type=float, default=600.0)
    parser.add_argument('--soak-processes', default='composed,separate',
                        help='the soak runs, one after the other: composed, separate or both '
                             '(default both)')
    parser.add_argument('--tune-trials', type=int, default=8)
    parser.add_argument('--tune-duration', type=float, default=20.0)
    parser.add_argument('--rt-priority', type=int, default=0,
                        help='also run the machine and single-host real-time sections with '
                             'SCHED_FIFO at this priority (needs the privilege); 0: not')
    parser.add_argument('--json', default=None, help='output file (default '
                        'results/bench/bench-<date-time>.json)')
    args = parser.parse_args(argv)
    sections = [s for s in args.sections.split(',') if s]
    unknown = sorted(set(sections) - set(SECTIONS))
    if unknown:
        parser.error(f'unknown section(s) {", ".join(unknown)}; choose from '
                     f'{", ".join(SECTIONS)}')
    out = {'machine': {'node': platform.node(), 'cores': os.cpu_count(),
                       'machine': platform.machine(), 'python': platform.python_version(),
                       'rmw': os.environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp'),
                       'date': datetime.datetime.now().isoformat(timespec='seconds')}}
    print(f'machine: {platform.node()} {platform.machine()}, {os.cpu_count()} cores, Python '
          f'{platform.python_version()}')
    if 'machine' in sections:
        runs = [('machine_stalls', 0)]
        if args.rt_priority > 0:
            runs.append(('machine_stalls_fifo', args.rt_priority))
        for key, prio in runs:
            m = machine_stalls(5.0, prio)
            out[key] = m
            print(f'\n[machine] busy loop, 5 s{f", SCHED_FIFO {prio}" if prio else ""}: '
                  f'{m["gaps_over_0.5ms"]} gaps > 0.5 ms, {m["gaps_over_1ms"]} > 1 ms, '
                  f'{m["gaps_over_2ms"]} > 2 ms ({m["gaps_over_2ms_per_s"]:.1f}/s), longest '
                  f'{m["max_gap_ms"]:.1f} ms')
    if 'realtime' in sections:
        r = measure_realtime(args.realtime_duration, args.law)
        out['realtime'] = r
        _print_realtime('\n[realtime] one host, separate processes', r)
        r = measure_realtime(args.realtime_duration, args.law, processes='composed')
        out['realtime_composed'] = r
        _print_realtime('\n[realtime] one host, composed (one process)', r)
        if args.rt_priority > 0:
            r = measure_realtime(args.realtime_duration, args.law, rt_priority=args.rt_priority)
            out['realtime_fifo'] = r
            _print_realtime('\n[realtime] one host', r)
    if 'two_hosts' in sections:
        try:
            r = two_hosts(args.realtime_duration, args.law)
            out['two_hosts'] = r
            _print_realtime('\n[two_hosts] network namespaces + veth', r)
        except (RuntimeError, OSError) as err:
            out['two_hosts'] = {'error': str(err)}
            print(f'\n[two_hosts] not run: {err}', file=sys.stderr)
    if 'lockstep' in sections:
        from tde_experiments.bench.choices import round_trip_floor, round_trip_one_process
        r = lockstep_throughput(args.law, args.lockstep_duration)
        local = in_process_loop(args.lockstep_duration, args.law)
        trips = {'two_processes': round_trip_floor('events', 'SYNCHRONOUS', 'reliable'),
                 'one_process': round_trip_one_process('events')}
        out['lockstep'] = r
        out['in_process'] = local
        out['round_trip_us'] = trips
        print(f'\n[lockstep] {args.lockstep_duration:g} s protocol, {args.law}, over ROS, side '
              'by side')
        for kind in ('bare', 'monitored'):
            for processes in ('separate', 'composed'):
                x = r[f'{kind}_{processes}']
                cpu = ', '.join(f'{k} {v:.0f}' for k, v in x.get('cpu_us_per_step', {}).items())
                print(f'    {kind:<9} {processes:<8} wall {x["wall_time_s"]:6.2f} s, '
                      f'{x["real_time_factor"]:5.2f}x real time, {x["us_per_step"]:4.0f} us '
                      f'per step{"; CPU us per step: " + cpu if cpu else ""}')
        print(f'    monitored torques separate == composed: '
              f'{r["monitored_identical_torques"]}')
        print(f'    round trip of two idle nodes (events executor): two processes '
              f'{trips["two_processes"]:.0f} us, one process {trips["one_process"]:.0f} us')
        print(f'    one process, no ROS: wall {local["wall_time_s"]:.2f} s, '
              f'{local["real_time_factor"]:.1f}x real time; max error [deg] '
              f'{np.round(local["max_error_deg"], 5).tolist()} (ROS: '
              f'{np.round(r["monitored"]["max_error_deg"], 5).tolist()})')
    if 'steps' in sections or 'scaling' in sections:
        counts = (3, 6, 7, 12) if 'scaling' in sections else (3,)
        table = {}
        print('\n[steps] median / p99 us: core step (reference + law) | node compute time '
              '(state to torque) | node callback without DDS')
        for n in counts:
            for law in LAWS:
                core = law_step_us(law, n)
                callback, compute = node_step_us(law, n)
                table[f'{law}/{n}'] = {'joints': n, 'law': law, 'core_step_us': core,
                                       'node_compute_us': compute,
                                       'node_callback_us': callback}
                print(f'    {law:<10} n={n:<3} {core["median"]:6.1f} / {core["p99"]:6.1f} | '
                      f'{compute["median"]:6.1f} / {compute["p99"]:6.1f} | '
                      f'{callback["median"]:6.1f} / {callback["p99"]:6.1f}')
        out['steps'] = table
        robots = ('at2', 'kuka_iiwa', 'panda') if 'scaling' in sections else ('at2',)
        for robot in robots:
            sub = substep_us(robot=robot)
            out['substep_us' if robot == 'at2' else f'substep_us/{robot}'] = sub
            print(f'    physics substep of {robot} (0.5 ms, armature + friction), median / '
                  f'p99 us: at rest {sub["rest"]["median"]:.1f} / {sub["rest"]["p99"]:.1f}, '
                  f'moving {sub["moving"]["median"]:.1f} / {sub["moving"]["p99"]:.1f}; in one '
                  f'advance() at rest {sub["advance_rest_mean"]:.1f} mean')
    if 'choices' in sections:
        from tde_experiments.bench.choices import round_trip_floor
        floor = {}
        print('\n[choices] DDS round trip of two idle processes (3000 x Float64MultiArray), us')
        for executor in ('events', 'single_threaded'):
            for publication in ('SYNCHRONOUS', 'ASYNCHRONOUS'):
                for reliability in ('reliable', 'best_effort'):
                    key = f'{executor}/{publication}/{reliability}'
                    floor[key] = round_trip_floor(executor, publication, reliability)
                    print(f'    {key:<42} {floor[key]:6.0f}')
        loops = {}
        print(f'[choices] bare lockstep loop, {args.lockstep_duration:g} s protocol')
        for executor, publication in (('events', 'SYNCHRONOUS'), ('events', 'ASYNCHRONOUS'),
                                      ('single_threaded', 'SYNCHRONOUS'),
                                      ('single_threaded', 'ASYNCHRONOUS')):
            key = f'{executor}/{publication}'
            r = bare_lockstep(args.law, args.lockstep_duration, executor=executor,
                              env={'RMW_FASTRTPS_PUBLICATION_MODE': publication})
            loops[key] = r
            cpu = ', '.join(f'{k} {v:.0f}' for k, v in r['cpu_us_per_step'].items())
            print(f'    {key:<30} {r["real_time_factor"]:.2f}x real time, '
                  f'{r["us_per_step"]:.0f} us per step; CPU us per step: {cpu}')
        print('[choices] bare lockstep loop composed (one process), executor of the process')
        from tde_experiments.composed import COMPOSED_EXECUTORS
        for executor in COMPOSED_EXECUTORS:
            key = f'composed/{executor}'
            r = bare_lockstep(args.law, args.lockstep_duration, processes='composed',
                              composed_executor=executor)
            loops[key] = r
            print(f'    {key:<30} {r["real_time_factor"]:.2f}x real time, '
                  f'{r["us_per_step"]:.0f} us per step; CPU us per step: '
                  f'{r["cpu_us_per_step"]["composed"]:.0f}')
        out['choices'] = {'round_trip_us': floor, 'lockstep': loops}
    if 'tuning' in sections:
        from tde_experiments.bench.tuning import control_waits, realtime_tuning
        from tde_ros_utils.spin import SWITCH_INTERVAL
        tuning: dict = {'control': {}, 'realtime': {}}
        print('\n[tuning] fis.input.Zero changed every 50 ms')
        print('    in this process, 6 s each: a 500 Hz control thread running the node\'s '
              'step; per step, the time it was blocked (waiting for the interpreter), ms: '
              'steps during a change | the other steps; a change\'s wall time and its cost '
              '(its steps\' blocked time beyond the others\' median), median / p99 / max')
        # (switch interval, changes, fresh): repeated values find their FIS built; fresh
        # ones build one per change, as tuning by hand does.
        runs = [(0.005, False, False), (0.005, True, False), (SWITCH_INTERVAL, False, False),
                (SWITCH_INTERVAL, True, False), (SWITCH_INTERVAL, True, True)]
        for interval, changes, fresh in runs:
            x = control_waits(interval, changes, fresh=fresh)
            tuning['control'][f'{interval * 1e3:g}ms/{changes}'
                              f'{"/fresh" if fresh else ""}'] = x
            kind = 'new' if fresh else 'old'
            print(f'    switch {interval * 1e3:>4g} ms, {x["changes"]:3d} changes'
                  f'{f" ({kind} values)" if changes else "":<13}: '
                  f'{_blocked(x["blocked_during_change_ms"])} | '
                  f'{_blocked(x["blocked_otherwise_ms"])}; a change {_change_ms(x)}, '
                  f'cost {_cost(x)}')
            for w, c in x['cost_per_window_ms'].items():
                print(f'        no change, the same cost of a {w} ms window every 50 ms: '
                      f'median {c["median"]:.2f}, p99 {c["p99"]:.2f}, max {c["max"]:.2f} ms, '
                      f'{c["over_0.5ms"]} > 0.5 ms')
        print('    real time over ROS, 6 s without then 6 s with changes: command gaps > 5 ms, '
              'p99 gap, the simulator\'s late commands')
        for processes in ('separate', 'composed'):
            for interval, fresh in ((0.005, False), (None, False), (None, True)):
                x = realtime_tuning(processes, interval, fresh=fresh)
                key = f'{processes}/{"5ms" if interval else "nodes"}{"/fresh" if fresh else ""}'
                tuning['realtime'][key] = x
                q, c = x['quiet'], x['changes']
                print(f'    {processes:<8} switch {"5 ms" if interval else "nodes":<5}'
                      f'{" new values" if fresh else "":<11}: quiet '
                      f'{q["over_5ms"]:3d} gaps > 5 ms, p99 {q["p99_ms"]:.2f} ms, '
                      f'{q["sim_late"]:3d} late | {c["changes"]} changes {c["over_5ms"]:3d} '
                      f'gaps > 5 ms, p99 {c["p99_ms"]:.2f} ms, {c["sim_late"]:3d} late')
        out['tuning'] = tuning
    if 'tune' in sections:
        from tde_experiments.bench.tune import tune_speedup
        r = tune_speedup(args.tune_trials, args.tune_duration)
        out['tune'] = r
        print(f'\n[tune] {r["trials"]} trials of {r["duration_s"]:g} s ({r["law"]}, in '
              f'process), {r["cores"]} cores, load average {r["load_before"]:.2f} before, '
              f'{r["load_after"]:.2f} after')
        for run in r['runs'].values():
            print(f'    {run["workers"]} worker(s), batches of {run["batch_size"]}: wall '
                  f'{run["wall_time_s"]:.2f} s, {run["trials_per_s"]:.2f} trials/s, a trial '
                  f'{run["trial_wall_s_median"]:.2f} s ({run["real_time_factor_per_worker"]:.1f}x '
                  'real time)')
        print(f'    speed-up 2 against 1 worker: {r["speedup"]:.2f}x; same rows: '
              f'{"yes" if r["identical_rows"] else "NO"}')
    if 'faults' in sections:
        from tde_experiments.faults.scenarios import report
        rows = report()
        out['faults'] = rows
        print(f'\n[faults] {len(rows)} scenarios in lockstep: peak error [deg], recovery [s], '
              'HOLDING / FAULT states')
        for name, row in rows.items():
            print(f'    {name:<20} {row["peak_error_deg"]:.4f}  {row["recovery_time_s"]:.3f}  '
                  f'{row["holding_states"]} / {row["fault_states"]}')
    if 'soak' in sections:
        for processes in [p for p in args.soak_processes.split(',') if p]:
            r = measure_realtime(args.soak_duration, args.law, processes=processes,
                                 wall_timeout=args.soak_duration + 300.0)
            out['soak' if processes == 'separate' else f'soak_{processes}'] = r
            _print_realtime(f'\n[soak] {args.soak_duration:g} s in real time, {processes}', r)
            late = np.array(r['late_per_window'])
            print(f'    late commands per 1 s window: max {late.max()}, windows with any '
                  f'{int((late > 0).sum())} of {late.size}, with > 5 (1 %) '
                  f'{int((late > 5).sum())}')
            for name, m in r['memory'].items():
                print(f'    {name} resident memory: {m["start_kib"] / 1024:.1f} -> '
                      f'{m["end_kib"] / 1024:.1f} MiB (max {m["max_kib"] / 1024:.1f}); first '
                      f'vs last minute {m["first_minute_mean_kib"] / 1024:.2f} -> '
                      f'{m["last_minute_mean_kib"] / 1024:.2f} MiB, '
                      f'{m["growth_kib_per_hour"] / 1024:.2f} MiB/h; after the first 5 min '
                      f'{m["after_5min_kib_per_hour"] / 1024:.2f} MiB/h (line fit); 5-min '
                      'means ' + ', '.join(f'{x / 1024:.2f}'
                                           for x in m['five_minute_means_kib']))
    path = args.json or os.path.join(
        'results', 'bench', f'bench-{datetime.datetime.now():%Y%m%d-%H%M%S}.json')
    os.makedirs(os.path.dirname(path) or '.', exist_ok=True)
    with open(path, 'w') as f:
        json.dump(out, f, indent=2)
    print(f'\nwritten: {path}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
