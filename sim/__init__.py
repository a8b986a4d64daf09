"""The SAPIEN world of the project: scenes built from scenarios, Tiago, faults, ground truth.

Entry point: `sim.world.World(scenario, seed)`; command line: ``python -m sim snapshot``.
"""
