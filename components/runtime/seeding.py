"""Per-component seeds: randomness comes from (run seed, component name), nothing else."""

from __future__ import annotations

import zlib

import numpy as np


def component_seed(run_seed: int, component: str) -> int:
    """A 63-bit seed for a component, stable across processes, Python and numpy versions."""
    sequence = np.random.SeedSequence([run_seed & 0xFFFFFFFF, zlib.crc32(component.encode())])
    low, high = (int(w) for w in sequence.generate_state(2, dtype=np.uint32))
    return (low | (high << 32)) >> 1
