"""
System test: the ``experiment`` executable end to end on a shortened protocol.

Two laws and one baseline, 1 s each, in one scenario: every run must leave a rosbag2 bag
that an independent reader (mcap + mcap_ros2, with the schemas embedded in the file) opens,
and the report must write summary.json, results.md and the figures, with numbers that agree
with the bags.
"""

import glob
import json
import os
import re

import pytest


LAWS = ('tdc', 'tde_fuzzy', 'pid')


@pytest.fixture(scope='module')
def results(run_experiment):
    return run_experiment('experiment', LAWS, 'default')


def test_every_run_is_a_bag_an_independent_reader_opens(results):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    for law in LAWS:
        bag = os.path.join(results, 'default', law)
        assert os.path.exists(os.path.join(bag, 'metadata.yaml'))
        (path,) = glob.glob(os.path.join(bag, '*.mcap'))
        counts, laws = {}, set()
        with open(path, 'rb') as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for schema, channel, message, decoded in reader.iter_decoded_messages():
                counts[channel.topic] = counts.get(channel.topic, 0) + 1
                if channel.topic == '/tde_fuzzy_controller/state':
                    laws.add(decoded.law)
        assert laws == {law}
        for topic in ('/joint_states', '/effort_controller/commands',
                      '/tde_fuzzy_controller/state', '/puma_sim/ground_truth', '/clock'):
            assert counts.get(topic, 0) >= 501, (law, topic, counts)


def test_report_files_and_numbers(results):
    from tde_experiments.bags.reader import crop, read_bag
    from tde_experiments.analysis.metrics import run_metrics
    summary = json.load(open(os.path.join(results, 'default', 'summary.json')))
    assert [r['law'] for r in summary['runs']] == list(LAWS)
    for name in ('desired_trajectory.png', 'tracking_errors.png', 'sliding_variables.png',
                 'control_inputs.png', 'results.md'):
        assert os.path.getsize(os.path.join(results, 'default', name)) > 1000
    assert os.path.exists(os.path.join(results, 'default', 'paper_laws', 'tracking_errors.png'))
    overall = json.load(open(os.path.join(results, 'summary.json')))
    assert list(overall['scenarios']) == ['default']
    for run in summary['runs']:
        assert run['steps'] == 501 and run['duration_s'] == pytest.approx(1.0)
        assert run['config']['law'] == run['law']
        again = run_metrics(crop(read_bag(run['bag']), 1.0))
        for joint, values in run['joints'].items():
            for key in ('rms_error_deg', 'max_error_deg', 'rms_s', 'effort_tv'):
                assert values[key] == pytest.approx(again['joints'][joint][key])
    with open(os.path.join(results, 'results.md')) as f:
        text = f.read()
    assert 'tde_fuzzy' in text and 'pid' in text
    # Every figure the overall results.md shows is there, relative to it.
    links = re.findall(r'!\[[^]]*\]\(([^)]+)\)', text)
    assert 'default/tracking_errors.png' in links
    for link in links:
        assert os.path.exists(os.path.join(results, link)), link
