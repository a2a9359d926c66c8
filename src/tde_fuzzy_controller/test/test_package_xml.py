"""package.xml declares exactly what this package's code, launch files and tests import."""

from pathlib import Path

from tde_ros_utils.package_imports import dependencies

DEPENDENCIES = dependencies(Path(__file__).resolve().parents[1])


def test_exec_depends_are_exactly_what_the_code_imports():
    declared, imported = DEPENDENCIES['exec']
    assert declared == imported


def test_test_depends_are_what_the_tests_import_besides():
    declared, imported = DEPENDENCIES['test']
    assert declared == imported
