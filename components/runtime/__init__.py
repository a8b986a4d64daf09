"""The runtime: the only code that talks to Zenoh or reads a clock (DESIGN §4.4).

Components declare a `ComponentSpec` and a pure `step`; the runtime runs them live
(`LiveRunner`, one process each, ``python -m components.runtime``), in-process, or under
replay, with the same `Stepper`.
"""

from components.runtime.barrier import InputBuffer, canonical_key
from components.runtime.bus import Bus, BusConfig
from components.runtime.contract import (
    Component,
    ComponentError,
    ComponentSpec,
    InputSpec,
    stamp,
    validate_spec,
)
from components.runtime.loader import build_component
from components.runtime.seeding import component_seed
from components.runtime.stepping import Stepper, StepResult

__all__ = [
    "Bus",
    "BusConfig",
    "Component",
    "ComponentError",
    "ComponentSpec",
    "InputBuffer",
    "InputSpec",
    "StepResult",
    "Stepper",
    "build_component",
    "canonical_key",
    "component_seed",
    "stamp",
    "validate_spec",
]
