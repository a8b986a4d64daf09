"""The smallest real system: a one-joint world and a proportional controller in lockstep.

It is what `make demo` ran before the full system existed, and what the runtime's integration
tests and the bus benchmark use: two real processes under the barrier, recorded to MCAP.
"""

from components.demo.p_controller import PController
from components.demo.point_mass import PointMassSim

__all__ = ["PController", "PointMassSim"]
