"""
A live parameter change builds only what it changes, and gives what a full build gives.

``build_settings(values, previous, changed)`` checks the changed names (and those whose
validators read them) and reuses the FIS and the law's set-up of ``previous`` when nothing
they are built from changed; the settings and the refusals must be those of a full build.
"""

import pytest

from tde_fuzzy_controller.fuzzy import FisConfig
from tde_fuzzy_controller.ros.fis_parameters import to_parameters
from tde_fuzzy_controller.ros.parameters import build_settings, PARAMETERS


def _values(**changes):
    values = {name: spec.default for name, spec in PARAMETERS.items()}
    values.update(to_parameters(FisConfig.paper()))
    values['law'] = 'tde_fuzzy'
    values.update({k.replace('__', '.'): v for k, v in changes.items()})
    return values


def _same(a, b) -> None:
    assert a.setup.config == b.setup.config
    assert a.setup.rest == b.setup.rest and a.setup.anti_windup == b.setup.anti_windup
    for name in ('period', 'initial_effort', 'baseline_config', 'supervision', 'reference',
                 'trajectory_limits', 'tolerances', 'feedback_period_ns'):
        assert getattr(a, name) == getattr(b, name), name


CHANGES = [
    {'fis.input.Zero': [-0.04, 0.0, 0.04]},
    {'fis.input_scale': 0.5},
    {'kp': [90.0, 100.0, 110.0]},
    {'k': [1.0, 2.0, 3.0], 'gamma': [0.5, 0.5, 0.5]},
    {'law': 'tde_tsm'},
    {'rest.fade_time': 0.05},
    {'max_joint_velocity': [5.0, 5.0, 5.0]},
    {'constraints.goal': [0.01, 0.01, 0.01]},
    {'law': 'pid'},
]


@pytest.mark.parametrize('change', CHANGES, ids=lambda c: ','.join(c))
def test_a_change_gives_the_full_builds_settings(change):
    before = build_settings(_values())
    values = {**_values(), **change}
    live = build_settings(values, before, change)
    _same(live, build_settings(values))
    fis_changed = any(name.startswith('fis.') for name in change)
    assert (live.setup.config.fis is before.setup.config.fis) == (not fis_changed)


def test_nothing_the_law_reads_changed_keeps_its_setup():
    before = build_settings(_values())
    change = {'constraints.goal': [0.01, 0.01, 0.01]}
    live = build_settings({**_values(), **change}, before, change)
    assert live.setup is before.setup   # the control thread sees no new set-up


BAD = [
    {'kp': [100.0, -1.0, 100.0]},
    {'kp': [100.0, 100.0]},
    {'fis.input.Zero': [0.05, 0.0, -0.05]},
    {'fis.input_scale': 0.0},
    {'law': 'fastest'},
    {'rest.deadband': [1e-5, 1e-5]},
]


@pytest.mark.parametrize('change', BAD, ids=lambda c: ','.join(c))
def test_a_bad_change_is_refused_with_the_full_builds_reason(change):
    before = build_settings(_values())
    values = {**_values(), **change}
    with pytest.raises(ValueError) as full:
        build_settings(values)
    with pytest.raises(ValueError) as live:
        build_settings(values, before, change)
    assert str(live.value) == str(full.value)
