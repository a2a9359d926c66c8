"""Deterministic fault injection between the simulator and the controller."""
