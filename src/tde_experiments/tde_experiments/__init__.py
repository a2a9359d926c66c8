"""
Tooling around the controller and the simulator.

Closed-loop harness, experiment, demo, bag recording and reading, analysis and figures,
fault injection and benchmarks.

It may import both :mod:`tde_fuzzy_controller` and :mod:`puma_sim_bridge`; nothing imports it.
"""
