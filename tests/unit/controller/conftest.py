"""Fixtures of the controller tests."""

from __future__ import annotations

import numpy as np
import pytest

from components.robot_model import RobotModel

from .helpers import talos, tiago


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20210823)


@pytest.fixture(scope="session")
def tiago_robot() -> RobotModel:
    return tiago()


@pytest.fixture(scope="session")
def talos_robot() -> RobotModel:
    return talos()
