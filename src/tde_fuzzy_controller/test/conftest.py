"""Fixtures shared by the FIS tests: the paper's FIS with both defuzzifiers."""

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
