"""Unit tests of the ROS-free fault-injection core (tde_experiments.faults.injector)."""

import math
from typing import NamedTuple

import pytest

from tde_experiments.faults.injector import Decision, FaultConfig, FaultInjector

PERIOD_NS = 2_000_000  # the simulator's 2 ms step


def stamp(k: int) -> int:
    return k * PERIOD_NS


class Run(NamedTuple):
    """One lockstep run: what the simulator got back and what the controller saw."""

    injector: FaultInjector
    answers: list   # per state k: the one command the simulator got for it
    seen: list      # the state indices the controller got, in order
    positions: list  # the positions the controller got, in order


def controller(k: int) -> tuple:
    """Fake controller: its command names the state it was computed from."""
    return (float(k), 1.0, 2.0)


def lockstep(config: FaultConfig, n: int, position=lambda k: (0.001 * k, -0.5, 0.25)) -> Run:
    """
    Drive the injector the way the lockstep simulator and the controller do.

    The simulator publishes state k and publishes nothing more until it has a command; the
    controller answers every state it gets. Fails unless each state gets exactly one answer.
    """
    injector = FaultInjector(config)
    answers, seen, positions = [], [], []
    for k in range(n):
        pending = [injector.on_state(stamp(k), position(k), payload=k)]
        got = []
        while pending:
            decision = pending.pop(0)
            if decision.answer is not None:
                got.append(tuple(decision.answer))
            if decision.deliver is not None:
                d = decision.deliver
                assert d.payload == d.stamp_ns // PERIOD_NS
                seen.append(d.payload)
                positions.append(tuple(d.positions))
                pending.append(injector.on_command(controller(d.payload)))
        assert len(got) == 1, f'state {k} answered {len(got)} times'
        assert not injector.waiting
        answers.append(got[0])
    return Run(injector, answers, seen, positions)


def check_invariants(run: Run, n: int) -> None:
    """Every state answered once, by the newest forwarded answer; the controller in order."""
    inj = run.injector
    assert inj.states == n
    assert inj.forwarded + inj.held_answers == n
    assert inj.held_answers == inj.dropped + inj.delayed
    assert inj.delayed == inj.stale + inj.held
    assert inj.unsolicited == 0 and inj.resends == 0
    assert run.seen == sorted(set(run.seen)), 'the controller saw a state twice or out of order'
    assert len(run.seen) == n - inj.dropped
    # The simulator's answer to state k is the controller's answer to the newest state <= k
    # whose answer was forwarded: a zero-order hold, never an answer to a later state.
    last = None
    for k, answer in enumerate(run.answers):
        index = int(answer[0])
        if index == k:
            last = k
        assert index == last, f'state {k} answered with the answer to state {index}'


def test_defaults_are_a_transparent_relay():
    n = 1000
    run = lockstep(FaultConfig(), n)
    check_invariants(run, n)
    assert run.answers == [controller(k) for k in range(n)]
    assert run.seen == list(range(n))
    assert run.positions == [(0.001 * k, -0.5, 0.25) for k in range(n)]
    c = run.injector.counters()
    assert c['forwarded'] == n and c['delivered'] == n
    assert all(c[name] == 0 for name in ('dropped', 'delayed', 'stale', 'disturbed',
                                         'held_answers', 'mismatched'))


def test_no_faults_passes_the_objects_through():
    inj = FaultInjector()
    positions, command = [0.1, 0.2, 0.3], [4.0, 5.0, 6.0]
    assert inj.on_state(0, positions).deliver.positions is positions
    assert inj.on_command(command).answer is command


def test_exact_drop_count_for_a_seed_and_zero_order_hold():
    n = 5000
    run = lockstep(FaultConfig(drop_fraction=0.1, seed=42), n)
    check_invariants(run, n)
    assert run.injector.dropped == 502   # pinned: the pattern is a function of the seed
    dropped = sorted(set(range(n)) - set(run.seen))
    assert len(dropped) == 502
    assert dropped[:5] == [1, 5, 21, 33, 47]
    for k in dropped:   # answered with the last forwarded command
        assert run.answers[k] == run.answers[k - 1]
    assert lockstep(FaultConfig(drop_fraction=0.1, seed=42), n).answers == run.answers
    other = lockstep(FaultConfig(drop_fraction=0.1, seed=43), n)
    assert other.seen != run.seen
    assert abs(other.injector.dropped - 500) < 4 * math.sqrt(n * 0.1 * 0.9)


def test_nothing_is_dropped_before_the_first_command():
    run = lockstep(FaultConfig(drop_fraction=1.0), 50)
    check_invariants(run, 50)
    assert run.seen == [0]
    assert run.answers == [controller(0)] * 50
    assert run.injector.dropped == 49


def test_drop_pattern_does_not_depend_on_the_other_faults():
    n = 3000
    plain = lockstep(FaultConfig(drop_fraction=0.2, seed=7), n)
    noisy = lockstep(FaultConfig(drop_fraction=0.2, seed=7, encoder_noise_std=0.01,
                                 delay_spike_period=0.2, delay_spike_duration=0.01,
                                 disturbance_duration=1.0, disturbance_torque=(0.0, 1.0, 0.0)), n)
    check_invariants(noisy, n)
    assert set(range(n)) - set(plain.seen) == set(range(n)) - set(noisy.seen)
    assert noisy.injector.delayed > 0 and noisy.injector.disturbed > 0


def test_spike_holds_states_and_delivers_them_in_a_burst_in_order():
    n = 1600  # 3.2 s: spikes at 1.0 s and 2.0 s and 3.0 s, 5 ms each
    run = lockstep(FaultConfig(delay_spike_period=1.0, delay_spike_duration=0.005), n)
    check_invariants(run, n)
    inj = run.injector
    assert (inj.delayed, inj.stale, inj.dropped, inj.held_answers) == (9, 9, 0, 9)
    assert run.seen == list(range(n))     # every state, once, in order
    for spike in (500, 1000, 1500):       # states 1.000, 1.002, 1.004 s held
        for k in (spike, spike + 1, spike + 2):
            assert run.answers[k] == controller(spike - 1)
        assert run.answers[spike + 3] == controller(spike + 3)


def test_burst_handshake_step_by_step():
    # Spikes of 4 ms every 10 ms: states 5 and 6 (10, 12 ms) are held, state 7 ends it.
    inj = FaultInjector(FaultConfig(delay_spike_period=0.01, delay_spike_duration=0.004))
    for k in range(5):
        d = inj.on_state(stamp(k), (0.0,), k)
        assert d.answer is None and d.deliver.payload == k and d.deliver.answers_simulator
        assert inj.on_command(controller(k)) == Decision(answer=controller(k))
    for k in (5, 6):
        assert inj.on_state(stamp(k), (0.0,), k) == Decision(answer=controller(4))
    assert inj.held == 2 and not inj.waiting
    burst = inj.on_state(stamp(7), (0.0,), 7)
    assert burst.answer is None          # the simulator waits for the answer to state 7
    delivered = [burst.deliver]
    for k in (5, 6):
        step = inj.on_command(controller(k))   # stale answer: consumed, next state out
        assert step.answer is None
        delivered.append(step.deliver)
    assert [d.payload for d in delivered] == [5, 6, 7]
    assert [d.answers_simulator for d in delivered] == [False, False, True]
    assert inj.on_command(controller(7)) == Decision(answer=controller(7))
    assert (inj.stale, inj.delayed, inj.forwarded) == (2, 2, 6)
    assert inj.on_command(controller(7)) == Decision()   # a second answer is not forwarded
    assert inj.unsolicited == 1


def test_drops_and_spikes_together_keep_one_answer_per_state():
    n = 5000
    config = FaultConfig(drop_fraction=0.5, seed=3, delay_spike_period=0.05,
                         delay_spike_duration=0.009)
    run = lockstep(config, n)
    check_invariants(run, n)
    inj = run.injector
    assert (inj.dropped, inj.delayed, inj.stale) == (2489, 493, 493)   # pinned for seed 3
    # The state after a spike was dropped: the held states wait for the next delivered one.
    seen = set(run.seen)
    cases = [k for k in range(1, n) if inj.in_spike(stamp(k - 1)) and
             not inj.in_spike(stamp(k)) and k not in seen and k - 1 in seen]
    assert cases, 'the seed no longer covers a dropped spike-ending state'
    for k in cases:
        nxt = min(j for j in seen if j > k)
        i = run.seen.index(nxt)
        assert run.seen[i - 1] == k - 1          # the held states went just before it
        assert run.answers[nxt] == controller(nxt)


def test_encoder_noise_statistics():
    n, std = 20000, 0.002
    true = (0.1, -0.2, 0.3)
    run = lockstep(FaultConfig(encoder_noise_std=std, seed=5), n, position=lambda k: true)
    noise = [[p[j] - true[j] for p in run.positions] for j in range(3)]
    for j, e in enumerate(noise):
        mean = sum(e) / n
        sd = math.sqrt(sum((x - mean) ** 2 for x in e) / (n - 1))
        kurtosis = sum((x - mean) ** 4 for x in e) / n / sd ** 4
        lag1 = sum(a * b for a, b in zip(e, e[1:])) / (n - 1) / sd ** 2
        assert abs(mean) < 5 * std / math.sqrt(n), (j, mean)
        assert abs(sd / std - 1.0) < 0.03, (j, sd)
        assert abs(kurtosis - 3.0) < 0.25, (j, kurtosis)   # Gaussian, not uniform (1.8)
        assert abs(lag1) < 5 / math.sqrt(n), (j, lag1)     # white
    r01 = sum(a * b for a, b in zip(noise[0], noise[1])) / n / std ** 2
    assert abs(r01) < 5 / math.sqrt(n)                     # independent across joints
    assert len({round(x, 15) for x in noise[0]}) == n      # a fresh draw for every state
    again = lockstep(FaultConfig(encoder_noise_std=std, seed=5), 100, position=lambda k: true)
    assert again.positions == run.positions[:100]
    other = lockstep(FaultConfig(encoder_noise_std=std, seed=6), 100, position=lambda k: true)
    assert other.positions != run.positions[:100]


def test_noise_reaches_only_the_controller():
    inj = FaultInjector(FaultConfig(encoder_noise_std=0.1, seed=1))
    sim_positions = [0.1, 0.2, 0.3]
    delivered = inj.on_state(0, sim_positions).deliver.positions
    assert sim_positions == [0.1, 0.2, 0.3]
    assert all(a != b for a, b in zip(delivered, sim_positions))


def test_disturbance_window_with_held_answers_inside():
    n = 400
    torque = (0.0, -2.0, 3.0)  # not on [0]: it names the state answered
    config = FaultConfig(disturbance_start=0.5, disturbance_duration=0.1,
                         disturbance_torque=torque, drop_fraction=0.3, seed=1)
    run = lockstep(config, n)
    check_invariants(run, n)
    undisturbed = lockstep(FaultConfig(drop_fraction=0.3, seed=1), n)
    window = range(250, 300)   # stamps 0.500 .. 0.598 s; 0.600 s is outside
    held = [k for k in window if run.answers[k][0] != k]
    assert held, 'the seed no longer puts a held answer inside the window'
    for k in range(n):
        expected = undisturbed.answers[k]
        if k in window:   # the raw command plus the torque, never the torque twice
            expected = tuple(c + t for c, t in zip(expected, torque))
        assert run.answers[k] == expected, k
    assert run.injector.disturbed == 50
    assert run.seen == undisturbed.seen


def test_disturbance_of_another_length_is_not_applied():
    inj = FaultInjector(FaultConfig(disturbance_duration=1.0, disturbance_torque=(1.0, 1.0)))
    inj.on_state(0, (0.0, 0.0, 0.0))
    assert inj.on_command((5.0, 5.0, 5.0)).answer == (5.0, 5.0, 5.0)
    assert (inj.mismatched, inj.disturbed) == (1, 0)


def test_zero_disturbance_torque_is_no_disturbance():
    run = lockstep(FaultConfig(disturbance_duration=10.0), 100)
    assert run.injector.disturbed == 0
    assert not FaultConfig(disturbance_duration=10.0).disturbance


def test_resend_of_a_state_the_relay_answered_gets_the_same_answer():
    inj = FaultInjector(FaultConfig(drop_fraction=1.0, disturbance_duration=1.0,
                                    disturbance_torque=(0.5, 0.0, 0.0)))
    inj.on_state(stamp(0), (0.0,))
    inj.on_command(controller(0))
    first = inj.on_state(stamp(1), (0.0,))
    assert inj.on_state(stamp(1), (0.0,)) == first == Decision(answer=(0.5, 1.0, 2.0))
    assert (inj.resends, inj.dropped, inj.held_answers, inj.disturbed) == (1, 1, 1, 2)


def test_resend_while_waiting_redelivers_the_same_noisy_state():
    inj = FaultInjector(FaultConfig(encoder_noise_std=0.01, seed=2))
    first = inj.on_state(stamp(0), (0.0, 0.0, 0.0), 'msg')
    again = inj.on_state(stamp(0), (0.0, 0.0, 0.0), 'msg again')
    assert again.deliver is first.deliver    # same noise: the controller sees one sample
    assert inj.on_command(controller(0)) == Decision(answer=controller(0))
    assert inj.on_command(controller(0)) == Decision()   # its late twin is not forwarded
    assert (inj.states, inj.resends, inj.delivered, inj.forwarded, inj.unsolicited) == \
        (1, 1, 2, 1, 1)


def test_resend_after_a_lost_answer_asks_the_controller_again():
    inj = FaultInjector()
    inj.on_state(stamp(0), (0.0,), 'state 0')
    inj.on_command(controller(0))              # forwarded, then lost on the way
    again = inj.on_state(stamp(0), (0.0,), 'state 0')
    assert again.deliver.payload == 'state 0' and again.answer is None
    assert inj.on_command(controller(0)) == Decision(answer=controller(0))
    assert (inj.resends, inj.forwarded) == (1, 2)


def test_resend_during_a_burst_redelivers_the_state_in_flight():
    inj = FaultInjector(FaultConfig(delay_spike_period=0.01, delay_spike_duration=0.002))
    for k in range(5):
        inj.on_state(stamp(k), (0.0,), k)
        inj.on_command(controller(k))
    inj.on_state(stamp(5), (0.0,), 5)            # held
    assert inj.on_state(stamp(6), (0.0,), 6).deliver.payload == 5
    assert inj.on_state(stamp(6), (0.0,), 6).deliver.payload == 5   # no answer for 1 s
    assert inj.on_command(controller(5)).deliver.payload == 6
    assert inj.on_command(controller(6)) == Decision(answer=controller(6))


def test_command_before_any_state_is_ignored():
    inj = FaultInjector()
    assert inj.on_command((1.0, 2.0, 3.0)) == Decision()
    assert inj.unsolicited == 1


@pytest.mark.parametrize('values, match', [
    ({'drop_fraction': 1.5}, 'drop_fraction'),
    ({'drop_fraction': -0.1}, 'drop_fraction'),
    ({'drop_fraction': float('nan')}, 'finite'),
    ({'seed': 1.5}, 'seed'),
    ({'seed': True}, 'seed'),
    ({'delay_spike_period': 1.0, 'delay_spike_duration': 1.0}, 'delay_spike_period'),
    ({'delay_spike_duration': 0.005}, 'delay_spike_period'),
    ({'delay_spike_period': -1.0}, 'delay_spike_period'),
    ({'encoder_noise_std': -0.001}, 'encoder_noise_std'),
    ({'disturbance_start': -1.0}, 'disturbance_start'),
    ({'disturbance_duration': float('inf')}, 'finite'),
    ({'disturbance_torque': []}, 'disturbance_torque'),
    ({'disturbance_torque': 'abc'}, 'disturbance_torque'),
    ({'disturbance_torque': [1.0, 'x']}, r'disturbance_torque\[1\]'),
    ({'drop_fraction': '0.1'}, 'drop_fraction'),
    ({'drop_rate': 0.1}, 'drop_rate'),
])
def test_bad_parameters_are_rejected_with_the_name(values, match):
    with pytest.raises(ValueError, match=match):
        FaultConfig.from_values(values)


def test_integers_are_accepted_for_seconds_and_torques():
    config = FaultConfig.from_values({'delay_spike_period': 1, 'delay_spike_duration': 0,
                                      'disturbance_torque': [1, 0, -2], 'seed': 3})
    assert config.delay_spike_period == 1.0 and isinstance(config.delay_spike_period, float)
    assert config.disturbance_torque == (1.0, 0.0, -2.0)


def test_describe():
    assert FaultConfig().describe() == 'no faults (transparent relay)'
    text = FaultConfig(drop_fraction=0.05, seed=9, delay_spike_period=1.0,
                       delay_spike_duration=0.005).describe()
    assert 'drop 0.05' in text and 'spikes of 0.005 s every 1 s' in text and 'seed 9' in text
