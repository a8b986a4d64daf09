"""Fixtures of the vision unit tests: the synthetic camera and a two-tag plate."""

from __future__ import annotations

import numpy as np
import pytest

from components import vision

from . import synthetic as syn

PLATE_TAG_SIZE_M = 0.06
PLATE_SPACING_M = 0.16
PLATE_IDS = (3, 7)


@pytest.fixture(scope="session")
def cam() -> syn.PinholeCamera:
    return syn.default_camera()


@pytest.fixture(scope="session")
def camera(cam: syn.PinholeCamera) -> vision.CameraModel:
    return vision.CameraModel(cam.K)


@pytest.fixture(scope="session")
def plate_specs() -> tuple[syn.TagSpec, ...]:
    return syn.plate_tags(PLATE_TAG_SIZE_M, PLATE_SPACING_M, PLATE_IDS)


def tag_map_of(specs: tuple[syn.TagSpec, ...], name: str = "plate") -> vision.TagMap:
    return vision.TagMap(tuple(vision.TagPlacement(s.tag_id, name, s.size_m, s.T_object_tag)
                          for s in specs))


@pytest.fixture(scope="session")
def plate_map(plate_specs: tuple[syn.TagSpec, ...]) -> vision.TagMap:
    return tag_map_of(plate_specs)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20210823)
