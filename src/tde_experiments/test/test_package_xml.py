"""package.xml declares exactly what this package's code, launch files and tests import."""

from pathlib import Path

from tde_ros_utils.package_imports import declared, imported_keys

PACKAGE = Path(__file__).resolve().parents[1]
NAME = PACKAGE.name


def _files(folder: str) -> list:
    return sorted(p for p in PACKAGE.joinpath(folder).rglob('*.py')
                  if '__pycache__' not in p.parts)


def _code() -> list:
    return _files(NAME) + _files('launch')


def test_exec_depends_are_exactly_what_the_code_imports():
    assert declared(PACKAGE / 'package.xml', 'exec_depend', 'depend') == \
        imported_keys(_code(), NAME)


def test_test_depends_are_what_the_tests_import_besides():
    extra = imported_keys(_files('test'), NAME) - imported_keys(_code(), NAME)
    assert declared(PACKAGE / 'package.xml', 'test_depend') == extra
