#!/usr/bin/env python3
"""
Print the pinned requirements of the current environment, for requirements.txt.

``pip freeze`` also lists the egg-info folders that the ROS wheels carry inside them
(``rclpy==7.1.5``, ``std_msgs==5.3.6``, ...): those are not distributions on PyPI, and a pin of
them fails to install. Only distributions that pip itself installed are kept.
"""

import json
import subprocess
import sys

report = json.loads(subprocess.run([sys.executable, '-m', 'pip', 'inspect', '--local'],
                                   check=True, capture_output=True, text=True).stdout)
pins = sorted(
    (d['metadata']['name'], d['metadata']['version']) for d in report['installed']
    if d.get('installer') == 'pip' and d['metadata']['name'].lower() != 'pip')
print('# Locked from requirements.in with Python 3.11 by `make lock`. Do not edit by hand.')
for name, version in pins:
    print(f'{name}=={version}')
