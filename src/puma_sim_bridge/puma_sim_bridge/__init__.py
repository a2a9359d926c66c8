"""Simulator bridge for the AT2 stand-in (PyBullet model, no ROS in the core)."""

import pkgutil

# The compiled extension (native.py) exists only in the colcon install: the package tests,
# which import these sources with the install on sys.path, find it there.  The sources come
# first, so nothing else is taken from the install.
__path__ = pkgutil.extend_path(__path__, __name__)
