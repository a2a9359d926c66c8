"""Benchmarks of the loop, the control step and the machine (timing measured, never asserted)."""
