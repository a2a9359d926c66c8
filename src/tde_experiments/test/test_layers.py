"""Nothing imports the tooling: no module of the other packages names tde_experiments."""

from pathlib import Path

from tde_ros_utils.package_imports import imported_modules

SRC = Path(__file__).resolve().parents[2]


def test_no_other_package_imports_the_tooling():
    for package in ('tde_fuzzy_controller', 'puma_sim_bridge', 'tde_ros_utils'):
        files = [p for p in (SRC / package).rglob('*.py') if '__pycache__' not in p.parts]
        assert files, package
        assert 'tde_experiments' not in imported_modules(files), package
