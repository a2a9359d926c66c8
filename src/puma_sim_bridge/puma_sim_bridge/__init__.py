"""Simulator bridge for the AT2 stand-in (PyBullet model, no ROS in the core)."""
