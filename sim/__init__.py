"""The SAPIEN world of the project: scenes built from scenarios, Tiago, faults, ground truth.

Library entry point: `sim.world.World(scenario, seed)`. Bus component:
`sim.component.SimComponent` (``python -m components.runtime --component
sim.component:SimComponent --config '{"scenario": ...}'``, or ``python -m sim SCENARIO
--run-id ID``). Picture: ``python -m sim snapshot``.
"""
