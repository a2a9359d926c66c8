"""
The FIS build helper process: the same tables and errors as a build here, and a fallback.

A changed FIS is built in ``python -m tde_fuzzy_controller.fuzzy.build_process`` so that
the controller node's parameter thread does not hold the interpreter for 5-20 ms; what it
returns must be what a build in this process gives, and a helper that is missing or dies
must leave the change to a build here.
"""

import dataclasses

import numpy as np
import pytest

from tde_fuzzy_controller.fuzzy import FisConfig, FisError, MamdaniFis
from tde_fuzzy_controller.fuzzy.build_process import FisBuildProcess, MAX_STARTS
from tde_fuzzy_controller.fuzzy.table import build


def _zero(z: float) -> FisConfig:
    sets = dict(FisConfig.paper().input_sets)
    sets['Zero'] = (-z, 0.0, z)
    return FisConfig.paper(input_sets=tuple(sets.items()))


@pytest.fixture
def helper():
    process = FisBuildProcess(timeout=30.0)
    yield process
    process.close()


def _remote(helper: FisBuildProcess, config: FisConfig) -> None:
    """Build ``config`` in the helper (started by this build if none runs)."""
    before = helper.remote_builds
    helper.build(config)
    assert helper.remote_builds == before + 1


def test_the_first_build_starts_the_helper_and_waits_for_it():
    # Not built here: that held the interpreter (the control thread's) for milliseconds.
    helper = FisBuildProcess(timeout=30.0, start_timeout=30.0)
    try:
        assert not helper.running
        helper.build(_zero(0.0470))
        assert (helper.remote_builds, helper.local_builds) == (1, 0) and helper.running
    finally:
        helper.close()


def test_a_helper_that_does_not_start_in_time_leaves_the_build_here():
    helper = FisBuildProcess(start_timeout=0.0)   # no answer can come that soon
    try:
        helper.build(_zero(0.0469))
        assert (helper.remote_builds, helper.local_builds) == (0, 1) and not helper.running
    finally:
        helper.close()


def test_the_helpers_table_is_the_one_built_here(helper):
    config = _zero(0.0482)
    build.cache_clear()
    _remote(helper, config)
    remote = MamdaniFis(config)           # from the cache the helper's answer went into
    build.cache_clear()
    local = MamdaniFis(config)
    assert build.cache_info().misses == 1
    np.testing.assert_array_equal(remote.breakpoints, local.breakpoints)
    x = np.linspace(-1.0, 1.0, 4001)
    np.testing.assert_array_equal(remote.evaluate_array(x), local.evaluate_array(x))


def test_a_failing_build_raises_the_same_error(helper):
    _remote(helper, _zero(0.0473))
    # Structurally valid, but PS -> NS breaks the stability condition x * fuzzy(x) > 0.
    bad = dataclasses.replace(FisConfig.paper(), rules=tuple(
        (a, 'NS' if a == 'PS' else b) for a, b in FisConfig.paper().rules))
    with pytest.raises(FisError) as here:
        build(bad)
    with pytest.raises(FisError) as there:
        helper.build(bad)
    assert str(there.value) == str(here.value)
    assert helper.running   # an invalid FIS is the user's error, not the helper's


def test_a_config_in_the_cache_is_not_sent(helper):
    config = _zero(0.0474)
    build(config)
    helper.build(config)
    assert (helper.remote_builds, helper.local_builds) == (0, 0) and not helper.running


def test_a_helper_that_dies_leaves_the_builds_here_and_is_restarted_once(helper):
    _remote(helper, _zero(0.0475))
    for start in range(1, MAX_STARTS + 1):
        helper._process.kill()                            # noqa: SLF001
        helper._process.wait()                            # noqa: SLF001
        local = helper.local_builds
        helper.build(_zero(0.0460 + 0.0001 * start))      # the loss is found: built here
        assert helper.local_builds == local + 1 and not helper.running
        helper.build(_zero(0.0450 + 0.0001 * start))      # a new helper, if any left
        assert helper.running == (start < MAX_STARTS)
        assert helper.ready(timeout=30.0) == (start < MAX_STARTS)
    helper.build(_zero(0.0440))
    assert not helper.running


def test_close_is_idempotent_and_stops_the_helper(helper):
    _remote(helper, _zero(0.0476))
    process = helper._process                              # noqa: SLF001
    helper.close()
    helper.close()
    assert process.poll() is not None and not helper.running
