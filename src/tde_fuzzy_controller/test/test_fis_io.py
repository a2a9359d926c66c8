"""Tests of .fis reading/writing and the FIS's ROS parameters (no ROS needed)."""

import array
import pathlib

import pytest

from tde_fuzzy_controller.fuzzy import (FisConfig, FisError, FisFileError, MamdaniFis,
                                        PAPER_INPUT_SETS, read_fis, write_fis)
from tde_fuzzy_controller.ros.fis_parameters import (from_parameters, parameter_name,
                                                     to_parameters)

PAPER_FIS = pathlib.Path(__file__).resolve().parents[1] / 'config' / 'paper.fis'

# What MATLAB's writefis produces for the paper's FIS (no comment lines, its number style).
MATLAB_TEXT = """[System]
Name='paper'
Type='mamdani'
Version=2.0
NumInputs=1
NumOutputs=1
NumRules=7
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='s'
Range=[-1 1]
NumMFs=7
MF1='NB':'trapmf',[-1.5 -1 -0.6 -0.3]
MF2='NM':'trimf',[-0.65 -0.23 -0.11]
MF3='NS':'trimf',[-0.285 -0.1 0]
MF4='Zero':'trimf',[-0.1 0 0.1]
MF5='PS':'trimf',[0 0.1 0.285]
MF6='PM':'trimf',[0.11 0.23 0.65]
MF7='PB':'trapmf',[0.3 0.6 1 1.5]

[Output1]
Name='u'
Range=[-1 1]
NumMFs=7
MF1='NB':'trapmf',[-1.5 -1 -0.9 -0.6]
MF2='NM':'trimf',[-0.8 -0.6 -0.3]
MF3='NS':'trimf',[-0.6 -0.3 -0.05]
MF4='Zero':'trimf',[-0.1 0 0.1]
MF5='PS':'trimf',[0.05 0.3 0.6]
MF6='PM':'trimf',[0.3 0.6 0.8]
MF7='PB':'trapmf',[0.6 0.9 1 1.5]

[Rules]
4, 4 (1) : 1
1, 1 (1) : 1
2, 2 (1) : 1
3, 3 (1) : 1
7, 7 (1) : 1
6, 6 (1) : 1
5, 5 (1) : 1
"""

OTHER = FisConfig(
    input_sets=(('N', (-2.0, -2.0, 0.0)), ('Z', (-0.5, 0.0, 0.5)),
                ('P', (0.0, 1.0 / 3.0, 2.0, 2.0))),
    output_sets=(('Neg', (-3.0, -1.0, -0.25)), ('Zer', (-0.25, 0.0, 0.25)),
                 ('Pos', (0.25, 1.0, 1e-5 + 3.0))),
    rules=(('P', 'Pos'), ('N', 'Neg'), ('Z', 'Zer')), input_range=(-2.0, 2.0),
    output_range=(-3.0, 3.0), input_scale=0.125, defuzzifier='centroid_101')


# --------------------------------------------------------------------------------------
# .fis
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize('cfg', [
    FisConfig.paper(), FisConfig.paper(defuzzifier='centroid_101'),
    FisConfig.paper(input_scale=0.05), OTHER,
    FisConfig.paper(rules=(('PS', 'NS'), ('NS', 'PS')), allow_unstable=True),
], ids=['paper', 'paper-101', 'scaled', 'other', 'unstable'])
def test_write_then_read_is_the_same_config(cfg):
    assert read_fis(write_fis(cfg)) == cfg


def test_config_paper_fis_is_the_papers_fis_as_written():
    assert read_fis(PAPER_FIS) == FisConfig.paper()
    assert read_fis(str(PAPER_FIS)) == FisConfig.paper()
    assert PAPER_FIS.read_text() == write_fis(FisConfig.paper())


def test_write_to_a_path(tmp_path):
    path = tmp_path / 'x.fis'
    text = write_fis(OTHER, path)
    assert path.read_text() == text
    assert read_fis(path) == OTHER


def test_written_text_is_matlab_fis():
    text = write_fis(FisConfig.paper())
    for line in ("Type='mamdani'", 'NumInputs=1', 'NumOutputs=1', 'NumRules=7',
                 "ImpMethod='min'", "AggMethod='max'", "DefuzzMethod='centroid'",
                 "MF1='NB':'trapmf',[-1.5 -1 -0.6 -0.3]", "MF2='NM':'trimf',[-0.65 -0.23 -0.11]",
                 '4, 4 (1) : 1'):
        assert f'\n{line}\n' in text
    # every line MATLAB would not understand is a % comment
    assert all(line.startswith(('%', '[')) or '=' in line or ' (1) : 1' in line
               for line in text.splitlines() if line)
    # the exact centroid and the 101-point one both write MATLAB's 'centroid'
    assert "\nDefuzzMethod='centroid'\n" in write_fis(FisConfig.paper(defuzzifier='centroid_101'))


def test_matlab_file_reads_as_the_centroid_matlab_computes():
    cfg = read_fis(MATLAB_TEXT)
    assert cfg == FisConfig.paper(defuzzifier='centroid_101')
    # and it evaluates to MATLAB's surface: -0.86564... at -0.8 (see test_fis)
    assert MamdaniFis(cfg).evaluate(-0.8) == pytest.approx(-168.8 / 195, abs=1e-15)


def test_reader_accepts_matlab_variants():
    text = MATLAB_TEXT.replace('4, 4 (1) : 1', '4 4 (1) : 1')       # pre-2.0 rule form
    text = text.replace('1, 1 (1) : 1', '1, 1 (1) : 2')              # OR: same with 1 input
    text = text.replace('[Input1]', '% a comment\n[Input1]')
    text = text.replace("AndMethod='min'\n", '')                     # MATLAB's default
    text = text.replace('\n', '\r\n')
    assert read_fis(text) == FisConfig.paper(defuzzifier='centroid_101')


def test_markers_choose_our_fields():
    text = ('% tde_fuzzy_controller.defuzzifier=centroid\n'
            '% tde_fuzzy_controller.input_scale=0.25\n'
            '% tde_fuzzy_controller.allow_unstable=true\n') + MATLAB_TEXT
    assert read_fis(text) == FisConfig.paper(input_scale=0.25, allow_unstable=True)


def _edit(old, new):
    assert old in MATLAB_TEXT, old
    return MATLAB_TEXT.replace(old, new, 1)


@pytest.mark.parametrize('text, match', [
    (_edit("Type='mamdani'", "Type='sugeno'"), r"line 3: Type='sugeno': type not supported"),
    (_edit('NumInputs=1', 'NumInputs=2'), r'line 5: NumInputs=2: only 1'),
    (_edit('NumOutputs=1', 'NumOutputs=2'), r'line 6: NumOutputs=2: only 1'),
    (_edit("AndMethod='min'", "AndMethod='prod'"), r"line 8: AndMethod='prod'.*only 'min'"),
    (_edit("OrMethod='max'", "OrMethod='probor'"), r'line 9: OrMethod'),
    (_edit("ImpMethod='min'", "ImpMethod='prod'"), r"line 10: ImpMethod='prod'"),
    (_edit("AggMethod='max'", "AggMethod='sum'"), r"line 11: AggMethod='sum'"),
    (_edit("DefuzzMethod='centroid'", "DefuzzMethod='bisector'"), r'line 12: DefuzzMethod'),
    (_edit('[Output1]', '[Input2]'), r'line 26: \[Input2\]: only one input'),
    (_edit('[Rules]', '[Output2]'), r'line 38: \[Output2\]: only one output'),
    (_edit("'trimf',[-0.65 -0.23 -0.11]", "'gaussmf',[0.1 -0.4]"),
     r"line 19: MF2 'NM': membership function 'gaussmf' not supported"),
    (_edit("'trimf',[-0.65 -0.23 -0.11]", "'trimf',[-0.65 -0.23]"),
     r"line 19: MF2 'NM': 'trimf' takes 3 parameters, got 2"),
    (_edit("'trimf',[-0.65 -0.23 -0.11]", "'trimf',[-0.65 -0.11 -0.23]"),
     r"line 19: MF2 'NM': .*must be ordered"),
    (_edit("MF2='NM'", "MF2='NB'"), r"line 19: MF2: name 'NB' already used by MF1"),
    (_edit("MF2='NM'", "MF2='N M'"), r'line 19: MF2: name .* must match'),
    (_edit('NumMFs=7', 'NumMFs=8'), r'line 17: NumMFs=8 but \[Input1\] has no MF8='),
    (_edit('Range=[-1 1]', 'Range=[1 -1]'), r'line 16: Range=\[1.0 -1.0\]: must be'),
    (_edit('NumRules=7', 'NumRules=6'), r'line 7: NumRules=6 but \[Rules\] has 7 rules'),
    (_edit('4, 4 (1) : 1', '4, 4 (0.5) : 1'), r'line 39: rule .*weight 0.5 not supported'),
    (_edit('4, 4 (1) : 1', '-4, 4 (1) : 1'), r'line 39: rule .*negated input set'),
    (_edit('4, 4 (1) : 1', '4, -4 (1) : 1'), r'line 39: rule .*negated output set'),
    (_edit('4, 4 (1) : 1', '0, 4 (1) : 1'), r'line 39: rule .*input index 0'),
    (_edit('4, 4 (1) : 1', '4, 9 (1) : 1'), r'line 39: rule .*output index 9 but .* only 7'),
    (_edit('4, 4 (1) : 1', '4 1, 4 (1) : 1'), r'line 39: rule .*one input and one output'),
    (_edit('4, 4 (1) : 1', '4, 4 (1) : 3'), r'line 39: rule .*connective 3'),
    (_edit('1, 1 (1) : 1', '4, 1 (1) : 1'), r"line 40: rule .*input set 'Zero' already has a "
                                            r'rule \(line 39\)'),
    (_edit("Version=2.0", 'Colour=blue'), r"line 4: unknown key 'Colour' in \[System\]"),
    (_edit('[System]', '% tde_fuzzy_controller.defuzzifier=bisector\n[System]'),
     r'line 1: tde_fuzzy_controller.defuzzifier=bisector'),
    (_edit('[System]', '% tde_fuzzy_controller.input_scal=2\n[System]'),
     r'line 1: unknown tde_fuzzy_controller.input_scal'),
    (_edit('[System]', '% tde_fuzzy_controller.input_scale=-2\n[System]'),
     r'line 1: tde_fuzzy_controller.input_scale=-2: expected a number > 0'),
    (MATLAB_TEXT.split('[Rules]')[0], r'no \[Rules\] section'),
    ("Name='x'\n" + MATLAB_TEXT, r"line 1: \"Name='x'\" before the first \[System\]"),
], ids=lambda v: v if len(v) < 60 else None)
def test_bad_fis_is_rejected_with_the_line(text, match):
    with pytest.raises(ValueError, match=match):
        read_fis(text)


def test_file_errors_name_the_file(tmp_path):
    path = tmp_path / 'bad.fis'
    path.write_text(_edit("ImpMethod='min'", "ImpMethod='prod'"))
    with pytest.raises(ValueError, match=r'bad\.fis, line 10: '):
        read_fis(path)


def test_file_errors_are_fis_file_errors_with_the_line(tmp_path):
    path = tmp_path / 'bad.fis'
    path.write_text(_edit("ImpMethod='min'", "ImpMethod='prod'"))
    with pytest.raises(FisFileError) as info:
        read_fis(path)
    assert (info.value.source, info.value.line, info.value.path) == (str(path), 10, ())
    assert isinstance(info.value, FisError)


@pytest.mark.parametrize('text, line, path, match', [
    (_edit("'trimf',[-0.65 -0.23 -0.11]", "'trimf',[1.5 2 3]"), 19, ('input', 'NM'),
     r"^\.fis text, line 19: input set 'NM': points \(1\.5, 2\.0, 3\.0\) lie outside "
     r'input_range \(-1\.0, 1\.0\)$'),
    (_edit("MF7='PB':'trapmf',[0.6 0.9 1 1.5]", "MF7='PB':'trapmf',[1.1 1.2 1.3 1.5]"), 36,
     ('output', 'PB'), r"^\.fis text, line 36: output set 'PB': points .* lie outside "
                       r'output_range'),
], ids=['input', 'output'])
def test_structural_faults_of_a_file_name_the_line_of_the_field(text, line, path, match):
    with pytest.raises(FisFileError, match=match) as info:
        read_fis(text)
    assert (info.value.line, info.value.path) == (line, path)


def test_write_rejects_an_invalid_config():
    with pytest.raises(ValueError, match='input_scale'):
        write_fis(FisConfig.paper(input_scale=-1.0))


# --------------------------------------------------------------------------------------
# ROS parameters
# --------------------------------------------------------------------------------------

def test_paper_parameters_by_hand():
    params = to_parameters(FisConfig.paper())
    assert params['fis.input_sets'] == ['NB', 'NM', 'NS', 'Zero', 'PS', 'PM', 'PB']
    assert params['fis.input.NB'] == [-1.5, -1.0, -0.6, -0.3]
    assert params['fis.output.PS'] == [0.05, 0.3, 0.6]
    assert params['fis.rules'] == ['Zero:Zero', 'NB:NB', 'NM:NM', 'NS:NS', 'PB:PB', 'PM:PM',
                                   'PS:PS']
    assert params['fis.input_range'] == [-1.0, 1.0]
    assert params['fis.input_scale'] == 1.0 and isinstance(params['fis.input_scale'], float)
    assert params['fis.defuzzifier'] == 'centroid'
    assert params['fis.allow_unstable'] is False
    assert len(params) == 2 + 7 + 7 + 6


@pytest.mark.parametrize('cfg', [FisConfig.paper(), OTHER,
                                 FisConfig.paper(defuzzifier='centroid_101', input_scale=3.0)],
                         ids=['paper', 'other', 'paper-101'])
def test_parameters_round_trip(cfg):
    assert from_parameters(to_parameters(cfg)) == cfg


def test_set_order_comes_from_the_sets_lists():
    params = to_parameters(OTHER)
    shuffled = dict(reversed(list(params.items())))        # ROS gives no order
    assert from_parameters(shuffled) == OTHER
    reordered = dict(params, **{'fis.input_sets': ['Z', 'P', 'N']})
    assert [n for n, _ in from_parameters(reordered).input_sets] == ['Z', 'P', 'N']


def test_missing_parameters_take_the_papers():
    assert from_parameters({}) == FisConfig.paper()
    assert from_parameters({'other.node.param': 3, 'kp': [1.0]}) == FisConfig.paper()
    cfg = from_parameters({'fis.input_scale': 2, 'fis.input.Zero': [-0.2, 0.0, 0.2]})
    assert cfg.input_scale == 2.0
    assert dict(cfg.input_sets)['Zero'] == (-0.2, 0.0, 0.2)
    assert dict(cfg.input_sets)['NB'] == dict(PAPER_INPUT_SETS)['NB']


def test_rclpy_arrays_are_accepted():
    values = {'fis.input.NB': array.array('d', [-1.5, -1.0, -0.6, -0.3]),
              'fis.input_range': array.array('d', [-1.0, 1.0])}
    assert from_parameters(values) == FisConfig.paper()


@pytest.mark.parametrize('values, match', [
    ({'fis.input.NB': [-1.0, 0.0]}, r'^fis\.input\.NB: expected 3 or 4 numbers, got 2'),
    ({'fis.output.PB': [0.6, 0.9, 1.0, 1.2, 1.5]}, r'^fis\.output\.PB: .*got 5'),
    ({'fis.input.NB': 'wide'}, r'^fis\.input\.NB: expected a list'),
    ({'fis.input.NB': [-1.5, -1.0, 'x']}, r"^fis\.input\.NB: 'x' is not a number"),
    ({'fis.input.NB': [-1.5, True, 0.0]}, r'^fis\.input\.NB: True is not a number'),
    ({'fis.input.NB': [-1.0, -1.5, -0.6]}, r'^fis\.input\.NB: .*must be ordered'),
    ({'fis.input.XX': [0.0, 0.1, 0.2]}, r"^fis\.input\.XX: set 'XX' is not listed in "
                                        r'fis\.input_sets'),
    ({'fis.input_sets': ['NB', 'QQ']}, r"^fis\.input\.QQ: missing"),
    ({'fis.output_sets': ['NB', 'NB']}, r"^fis\.output_sets: set name 'NB' appears twice"),
    ({'fis.input_sets': 'NB'}, r'^fis\.input_sets: expected a list'),
    ({'fis.input_sets': ['N-B']}, r'^fis\.input_sets: set name .* must match'),
    ({'fis.rules': ['NB-NB']}, r"^fis\.rules\[0\]: expected 'INPUT_SET:OUTPUT_SET'"),
    ({'fis.rules': ['NB:NB', 'NB:']}, r'^fis\.rules\[1\]: expected'),
    ({'fis.rules': ['NB:NB', 'NB:PB']}, r"^fis\.rules\[1\] NB->PB: input set 'NB' already"),
    ({'fis.rules': ['NB:XX']}, r"^fis\.rules\[0\] NB->XX: no output set 'XX'"),
    ({'fis.rules': [1, 2]}, r'^fis\.rules: 1 is not a string'),
    ({'fis.input_range': [-1.0]}, r'^fis\.input_range: expected 2 numbers, got 1'),
    ({'fis.output_range': [1.0, -1.0]}, r'^fis\.output_range: must be ordered'),
    ({'fis.input_scale': '1.0'}, r'^fis\.input_scale: expected a number'),
    ({'fis.input_scale': 0.0}, r'^fis\.input_scale: must be a finite number > 0'),
    ({'fis.defuzzifier': 3}, r'^fis\.defuzzifier: expected a string'),
    ({'fis.defuzzifier': 'centroid101'}, r"^fis\.defuzzifier: unknown 'centroid101'"),
    ({'fis.allow_unstable': 'true'}, r'^fis\.allow_unstable: expected true or false'),
    ({'fis.input_scales': 1.0}, r'^fis\.input_scales: unknown parameter'),
], ids=lambda v: None if isinstance(v, dict) else v)
def test_bad_parameters_are_rejected_naming_the_parameter(values, match):
    with pytest.raises(ValueError, match=match):
        from_parameters(values)


@pytest.mark.parametrize('path, name', [
    (('input', 'Zero'), 'fis.input.Zero'), (('output', 'PB'), 'fis.output.PB'),
    (('rules', 3), 'fis.rules[3]'), (('input_range',), 'fis.input_range'),
    (('output_sets',), 'fis.output_sets'), ((), 'fis'),
])
def test_parameter_names_of_field_paths(path, name):
    assert parameter_name(path) == name


def test_stability_is_checked_when_built():
    values = {'fis.rules': ['Zero:Zero', 'PS:NS', 'NS:NS']}
    cfg = from_parameters(values)
    with pytest.raises(ValueError, match='x \\* fuzzy\\(x\\) > 0 fails'):
        MamdaniFis(cfg)
    MamdaniFis(from_parameters(dict(values, **{'fis.allow_unstable': True})))
