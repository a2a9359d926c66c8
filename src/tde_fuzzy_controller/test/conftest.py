"""Fixtures: the paper's FIS with both defuzzifiers (FIS tests), the node harness."""

import pytest

from tde_fuzzy_controller.fuzzy import FisConfig, MamdaniFis


@pytest.fixture(scope='module')
def paper():
    """Return the paper's FIS (exact centroid)."""
    return MamdaniFis(FisConfig.paper())


@pytest.fixture(scope='module')
def paper_101():
    """Return the paper's FIS with MATLAB's 101-point centroid."""
    return MamdaniFis(FisConfig.paper(defuzzifier='centroid_101'))


@pytest.fixture
def harness(request):
    """Start the controller node and a peer (node_harness.start, imported here: rclpy)."""
    from node_harness import start
    yield from start(request)
