"""TagMap / TagPlacement: lookups, conventions and validation errors that name the tag."""

from __future__ import annotations

import numpy as np
import pytest

from components import vision


def _placement(tag_id: int = 1, obj: str = "part", size: float = 0.05,
               T: np.ndarray | None = None) -> vision.TagPlacement:
    return vision.TagPlacement(tag_id, obj, size, np.eye(4) if T is None else T)


def test_lookup_by_id_and_by_object() -> None:
    tm = vision.TagMap((_placement(1, "part"), _placement(2, "drill"), _placement(5, "part")))
    assert tm.object_names == ("part", "drill")
    assert [p.tag_id for p in tm.tags_of("part")] == [1, 5]
    drill = tm.get(2)
    assert drill is not None and drill.object_name == "drill"
    assert tm.get(99) is None
    assert 5 in tm and 99 not in tm


def test_unknown_object_raises_with_available_names() -> None:
    tm = vision.TagMap((_placement(1, "part"),))
    with pytest.raises(vision.UnknownObject, match=r"'box'.*part"):
        tm.tags_of("box")


def test_duplicate_id_names_the_tag_and_both_objects() -> None:
    with pytest.raises(vision.InvalidTagMap, match=r"tag 4: .*'part'.*'drill'"):
        vision.TagMap((_placement(4, "part"), _placement(4, "drill")))


@pytest.mark.parametrize("size", [0.0, -0.05, float("nan")])
def test_non_positive_size_is_rejected(size: float) -> None:
    with pytest.raises(vision.InvalidTagMap, match="tag 9: size_m"):
        _placement(9, size=size)


def test_non_rigid_transform_is_rejected() -> None:
    T = np.eye(4)
    T[0, 0] = 2.0
    with pytest.raises(vision.InvalidTagMap, match=r"tag 3: .*rigid"):
        _placement(3, T=T)
    mirror = np.diag([1.0, 1.0, -1.0, 1.0])
    with pytest.raises(vision.InvalidTagMap, match="tag 3"):
        _placement(3, T=mirror)


def test_id_out_of_family_range_is_rejected() -> None:
    with pytest.raises(vision.InvalidTagMap, match="tag 587"):
        _placement(587)


def test_errors_share_the_package_root() -> None:
    assert issubclass(vision.InvalidTagMap, vision.VisionError)
    assert issubclass(vision.UnknownObject, vision.VisionError)


def test_corner_order_is_aruco_order_in_the_tag_frame() -> None:
    c = vision.compute_tag_corners(0.1)
    np.testing.assert_array_equal(
        c, [[-0.05, 0.05, 0], [0.05, 0.05, 0], [0.05, -0.05, 0], [-0.05, -0.05, 0]])


def test_corners_in_object_apply_the_placement() -> None:
    T = np.eye(4)
    T[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # 90 deg about z
    T[:3, 3] = [0.2, 0.0, 0.01]
    c = _placement(1, size=0.1, T=T).corners_in_object()
    np.testing.assert_allclose(c[0], [0.2 - 0.05, -0.05, 0.01])


def test_placement_transform_is_read_only() -> None:
    p = _placement(1)
    with pytest.raises(ValueError, match="read-only"):
        p.T_object_tag[0, 3] = 1.0
