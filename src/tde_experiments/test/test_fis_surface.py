"""Tests of the fis_surface command line (no ROS): CSV values, PNG files, sources."""

import csv

from pathlib import Path

import numpy as np
import pytest

from tde_fuzzy_controller.fuzzy import FisConfig, MamdaniFis
from tde_fuzzy_controller.fuzzy import write_fis
from tde_experiments.analysis.fis_surface import main

PNGS = ('fis_surface.png', 'fis_comparison.png', 'fis_comparison_zoom.png',
        'fis_membership.png')


def _read_csv(path):
    with open(path, newline='') as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def _run(tmp_path, *args):
    out = tmp_path / 'out'
    assert main([*args, '--points', '11', '--out-dir', str(out)]) == 0
    return out


def test_default_writes_the_papers_surface(tmp_path, capsys):
    out = _run(tmp_path)
    header, rows = _read_csv(out / 'fis_surface.csv')
    assert header == ['x', 'fuzzy', 'tsm', 'linear']
    assert rows.shape == (11, 4)
    x = rows[:, 0]
    np.testing.assert_allclose(x, np.linspace(-1.0, 1.0, 11), rtol=0, atol=1e-15)
    np.testing.assert_array_equal(rows[:, 3], x)
    # tsm = sig(x)^0.4 by hand at x = -0.8 and 0.2; 0 at 0
    assert rows[1, 2] == pytest.approx(-(0.8 ** 0.4))
    assert rows[6, 2] == pytest.approx(0.2 ** 0.4)
    assert rows[5, 2] == 0.0
    # fuzzy: -0.86 where only NB fires (x <= -0.65), 0 at 0, odd
    np.testing.assert_allclose(rows[:2, 1], -0.86, atol=1e-15)
    assert rows[5, 1] == 0.0
    np.testing.assert_allclose(rows[::-1, 1], -rows[:, 1], atol=1e-15)
    fis = MamdaniFis(FisConfig.paper())
    np.testing.assert_allclose(rows[:, 1], [fis.evaluate(v) for v in x], rtol=0, atol=1e-15)
    printed = capsys.readouterr().out.split()
    assert printed == [str(out / name) for name in ('fis_surface.csv',) + PNGS]
    for name in PNGS:
        data = (out / name).read_bytes()
        assert data[:8] == b'\x89PNG\r\n\x1a\n' and len(data) > 10000


def test_gamma_changes_the_tsm_column(tmp_path):
    out = _run(tmp_path, '--gamma', '0.5')
    _, rows = _read_csv(out / 'fis_surface.csv')
    np.testing.assert_allclose(rows[:, 2], np.sign(rows[:, 0]) * np.sqrt(np.abs(rows[:, 0])))


def test_fis_file_source(tmp_path):
    path = tmp_path / 'p101.fis'
    write_fis(FisConfig.paper(defuzzifier='centroid_101'), path)
    out = _run(tmp_path, '--fis', str(path))
    _, rows = _read_csv(out / 'fis_surface.csv')
    assert rows[1, 1] == pytest.approx(-168.8 / 195, abs=1e-15)     # MATLAB's centroid


def test_params_source_with_nested_keys(tmp_path):
    yaml_path = tmp_path / 'controller.yaml'
    yaml_path.write_text(
        'tde_fuzzy_controller:\n'
        '  ros__parameters:\n'
        '    kp: [100.0, 100.0, 100.0]\n'
        '    fis:\n'
        '      input_scale: 2.0\n'
        '      input:\n'
        '        Zero: [-0.2, 0.0, 0.2]\n')
    out = _run(tmp_path, '--params', str(yaml_path))
    _, rows = _read_csv(out / 'fis_surface.csv')
    np.testing.assert_allclose(rows[:, 0], np.linspace(-2.0, 2.0, 11), atol=1e-15)
    fis = MamdaniFis(FisConfig.paper(
        input_scale=2.0,
        input_sets=tuple((n, (-0.2, 0.0, 0.2) if n == 'Zero' else p)
                         for n, p in FisConfig.paper().input_sets)))
    np.testing.assert_allclose(rows[:, 1], [fis.evaluate(v) for v in rows[:, 0]], atol=1e-15)


def test_params_without_fis_keys_is_the_paper(tmp_path):
    yaml_path = tmp_path / 'controller.yaml'
    yaml_path.write_text('tde_fuzzy_controller:\n  ros__parameters:\n    law: tdc\n')
    _, rows = _read_csv(_run(tmp_path, '--params', str(yaml_path)) / 'fis_surface.csv')
    _, paper = _read_csv(_run(tmp_path / 'b') / 'fis_surface.csv')
    np.testing.assert_array_equal(rows, paper)


@pytest.mark.parametrize('yaml_text, match', [
    ('tde_fuzzy_controller:\n  ros__parameters:\n    fis:\n      input_scale: -1.0\n',
     'fis.input_scale'),
    ('other_node:\n  ros__parameters:\n    x: 1\n', 'no tde_fuzzy_controller'),
], ids=['bad-value', 'no-node'])
def test_bad_params_fail_with_a_message(tmp_path, capsys, yaml_text, match):
    yaml_path = tmp_path / 'controller.yaml'
    yaml_path.write_text(yaml_text)
    assert main(['--params', str(yaml_path), '--out-dir', str(tmp_path / 'o')]) == 1
    assert match in capsys.readouterr().err
    assert not (tmp_path / 'o').exists()


def test_bad_arguments_exit_2(tmp_path):
    for argv in (['--points', '1'], ['--gamma', '-1'], ['--fis', 'a', '--params', 'b']):
        with pytest.raises(SystemExit) as exc:
            main(argv + ['--out-dir', str(tmp_path)])
        assert exc.value.code == 2
    assert main(['--fis', str(tmp_path / 'missing.fis')]) == 1


def test_export_fis_from_a_params_yaml(tmp_path):
    from tde_fuzzy_controller.fuzzy import read_fis
    params = tmp_path / 'controller.yaml'
    params.write_text('tde_fuzzy_controller:\n  ros__parameters:\n    fis:\n'
                      '      input:\n        Zero: [-0.2, 0.0, 0.2]\n')
    exported = tmp_path / 'tuned.fis'
    _run(tmp_path, '--params', str(params), '--export-fis', str(exported))
    config = read_fis(exported)
    assert dict(config.input_sets)['Zero'] == (-0.2, 0.0, 0.2)
    assert config == FisConfig.paper(input_sets=tuple(
        (n, (-0.2, 0.0, 0.2) if n == 'Zero' else p) for n, p in FisConfig.paper().input_sets))


def _installed_config(name: str) -> str:
    """Return the path of a file of the controller's config/ folder (the one it installs)."""
    return str(Path(__file__).resolve().parents[2] / 'tde_fuzzy_controller' / 'config' / name)


def test_the_projects_own_controller_yaml_and_its_export(tmp_path):
    # The README's command on the shipped file (it has fis.file: '' beside the fis.* values).
    from tde_fuzzy_controller.fuzzy import read_fis
    exported = tmp_path / 'from_yaml.fis'
    out = _run(tmp_path, '--params', _installed_config('controller.yaml'),
               '--export-fis', str(exported))
    _, rows = _read_csv(out / 'fis_surface.csv')
    fis = MamdaniFis(FisConfig.paper())
    np.testing.assert_allclose(rows[:, 1], [fis.evaluate(v) for v in rows[:, 0]], atol=1e-15)
    assert read_fis(exported) == FisConfig.paper()
    assert read_fis(_installed_config('paper.fis')) == FisConfig.paper()


def test_fis_file_in_the_params_wins_as_in_the_controller(tmp_path):
    write_fis(FisConfig.paper(defuzzifier='centroid_101'), tmp_path / 'tuned.fis')
    params = tmp_path / 'controller.yaml'
    # Relative to the YAML (the test runs elsewhere); the fis.* value beside it is ignored.
    params.write_text('tde_fuzzy_controller:\n  ros__parameters:\n    fis:\n'
                      '      file: tuned.fis\n      input:\n        Zero: [-0.2, 0.0, 0.2]\n')
    _, rows = _read_csv(_run(tmp_path, '--params', str(params)) / 'fis_surface.csv')
    assert rows[1, 1] == pytest.approx(-168.8 / 195, abs=1e-15)     # MATLAB's centroid
    params.write_text('tde_fuzzy_controller:\n  ros__parameters:\n    fis:\n      file: 3\n')
    assert main(['--params', str(params), '--out-dir', str(tmp_path / 'o')]) == 1
