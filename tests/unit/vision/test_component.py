"""The vision component on synthetic images of the deburring scenario's tags."""

from __future__ import annotations

from pathlib import Path

import msgspec
import numpy as np
import pytest

from bus_schemas import (
    CameraImage,
    CameraIntrinsics,
    Event,
    Header,
    ObjectPoses,
    TagDetections,
    encode,
    from_numpy,
)
from components.runtime import ComponentError, Stepper, build_component, validate_spec
from components.scenario import load_scenario
from components.vision.component import VisionComponent, VisionComponentConfig

from . import synthetic as syn

SCENARIO = str(Path(__file__).resolve().parents[3] / "scenarios" / "deburring.toml")
PERIOD_NS = 100_000_000


def _specs(object_name: str, extra: tuple[syn.TagSpec, ...] = ()) -> tuple[syn.TagSpec, ...]:
    tags = load_scenario(SCENARIO).tag_map().values()
    return (
        *(
            syn.TagSpec(p.tag_id, p.size_m, np.array(p.T_object_tag))
            for p in tags
            if p.object_name == object_name
        ),
        *extra,
    )


# The part 1 m ahead facing the camera; the drill's tag facing the camera 0.7 m ahead.
T_CAM_PART = syn.facing_camera(1.0, (0.3, 1.0, 0.0), 0.25)
_T_DRILL_TAG = np.array(load_scenario(SCENARIO).tag_map()[10].T_object_tag)
_T_CAM_DRILL_TAG = syn.facing_camera(0.7, (1.0, 0.2, 0.0), 0.3, (0.01, 0.0))
T_CAM_DRILL = _T_CAM_DRILL_TAG @ np.linalg.inv(_T_DRILL_TAG)
STRANGER = syn.TagSpec(42, 0.05, syn.transform(np.eye(3), [0.0, 0.0, 0.0005]))


def _render(objects, rng) -> np.ndarray:
    cam = syn.default_camera()
    planes = [
        (syn.tag_planar_texture(t.tag_id, t.size_m), T @ t.T_object_tag)
        for specs, T in objects
        for t in specs
    ]
    scene = syn.Scene(syn.textured_background(cam, rng), tuple(planes))
    return syn.finish(syn.render(cam, scene, supersample=3), rng, 2.0, 0.4)


@pytest.fixture(scope="module")
def grey_images() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(7)
    both = [(_specs("part"), T_CAM_PART), (_specs("drill"), T_CAM_DRILL)]
    stranger = [(_specs("part", (STRANGER,)), T_CAM_PART)]
    return {
        "both": _render(both, rng),
        "stranger": _render(stranger, rng),
        "blank": syn.finish(syn.textured_background(syn.default_camera(), rng), rng, 2.0),
    }


def _image(grey: np.ndarray | None, stamp_ns: int, *, rgb: bool = True) -> CameraImage:
    cam = syn.default_camera()
    K = cam.K
    pixels = None
    if grey is not None:
        pixels = from_numpy(np.repeat(grey[:, :, None], 3, axis=2) if rgb else grey)
    return CameraImage(
        header=Header(stamp_ns=stamp_ns, seq=stamp_ns // PERIOD_NS, source="sim"),
        camera="head",
        frame="xtion_rgb_optical_frame",
        encoding="rgb8" if rgb else "mono8",
        width_px=cam.width_px,
        height_px=cam.height_px,
        intrinsics=CameraIntrinsics(K[0, 0], K[1, 1], K[0, 2], K[1, 2]),
        pixels=pixels,
        dropped=grey is None,
    )


@pytest.fixture(scope="module")
def component() -> VisionComponent:
    return VisionComponent(VisionComponentConfig(scenario=SCENARIO))


def _run(component, images):
    state = component.initial_state(0)
    outputs = []
    for image in images:
        state, out = component.step(state, [image], image.header.stamp_ns)
        outputs.append(out)
    return state, outputs


def _of(outputs, kind):
    return [m for m in outputs if isinstance(m, kind)]


def test_poses_found_and_stamped_with_the_image_stamp(component, grey_images) -> None:
    state, (out,) = _run(component, [_image(grey_images["both"], 3 * PERIOD_NS)])
    (dets,), (poses,) = _of(out, TagDetections), _of(out, ObjectPoses)
    assert dets.header.stamp_ns == poses.header.stamp_ns == 3 * PERIOD_NS
    every_tag = sorted(load_scenario(SCENARIO).tag_map())
    assert [d.tag_id for d in dets.detections] == every_tag and dets.unknown_ids == ()
    assert poses.frame == "xtion_rgb_optical_frame" and not poses.image_dropped
    found = {o.name: o for o in poses.objects}
    assert set(found) == {"part", "drill"}
    assert found["part"].n_tags == 4 and found["drill"].tag_ids == (10, 11)
    # four tags: sub-millimetre; one 4 cm tag at 0.7 m: a few mm and about a degree
    for name, T_true, tol_mm, tol_deg in (
        ("part", T_CAM_PART, 1.0, 0.2),
        ("drill", T_CAM_DRILL, 5.0, 2.0),
    ):
        pos_mm, rot_deg = syn.pose_error(found[name].T_camera_object.matrix(), T_true)
        assert pos_mm < tol_mm and rot_deg < tol_deg, (name, pos_mm, rot_deg)
    assert state.tracking_of("head") is not None and state.frames == 1


def test_mono8_images_give_the_same_result(component, grey_images) -> None:
    _, (rgb,) = _run(component, [_image(grey_images["both"], 0)])
    _, (mono,) = _run(component, [_image(grey_images["both"], 0, rgb=False)])
    assert [encode(m) for m in rgb] == [encode(m) for m in mono]


def test_blank_and_dropped_images_give_explicit_empty_results(component, grey_images) -> None:
    state, (blank, dropped) = _run(
        component, [_image(grey_images["blank"], 0), _image(None, PERIOD_NS)]
    )
    for out, was_dropped, stamp_ns in ((blank, False, 0), (dropped, True, PERIOD_NS)):
        (dets,), (poses,) = _of(out, TagDetections), _of(out, ObjectPoses)
        assert dets.detections == () and poses.objects == ()
        assert poses.image_dropped is was_dropped
        assert dets.header.stamp_ns == poses.header.stamp_ns == stamp_ns
        assert _of(out, Event) == []
    assert (state.frames, state.dropped_frames) == (2, 1)


def test_unknown_ids_are_listed_counted_and_reported_once(component, grey_images) -> None:
    images = [_image(grey_images["stranger"], k * PERIOD_NS) for k in range(2)]
    state, outs = _run(component, images)
    for out in outs:
        (dets,), (poses,) = _of(out, TagDetections), _of(out, ObjectPoses)
        assert dets.unknown_ids == (42,) and 42 in [d.tag_id for d in dets.detections]
        assert [o.name for o in poses.objects] == ["part"]
    events = [_of(out, Event) for out in outs]
    assert [e.kind for e in events[0]] == ["unknown_tag"] and events[1] == []
    assert events[0][0].values["tag_id"] == 42.0
    assert state.unknown_detections == 2 and state.unknown_ids == (42,)


def test_an_unreadable_image_gives_an_event_and_empty_results(component, grey_images) -> None:
    image = _image(grey_images["both"], 0)
    bad = [
        msgspec.structs.replace(image, width_px=320),
        msgspec.structs.replace(image, intrinsics=CameraIntrinsics(-1.0, 500.0, 320.0, 240.0)),
        msgspec.structs.replace(image, encoding="bgr16"),
    ]
    state, outs = _run(component, bad)
    for out in outs:
        assert _of(out, ObjectPoses)[0].objects == ()
        assert [e.kind for e in _of(out, Event)] == ["invalid_image"]
    assert state.invalid_frames == 3


def test_same_images_give_identical_bytes(component, grey_images) -> None:
    images = [
        _image(grey_images[k], i * PERIOD_NS)
        for i, k in enumerate(("both", "both", None, "both", "blank", "both"))
        if k is not None
    ] + [_image(None, 9 * PERIOD_NS)]
    runs = []
    for _ in range(2):
        stepper = Stepper(component)
        state = component.initial_state(0)
        payloads = []
        for image in images:
            result = stepper.run(state, [("sim/image", image)], image.header.stamp_ns)
            state = result.state
            payloads += [encode(m) for _, m in result.published]
        runs.append(payloads)
    assert len(runs[0]) == 2 * len(images) and runs[0] == runs[1]


def test_roi_tracking_state_lives_in_the_component_state(component, grey_images) -> None:
    images = [_image(grey_images["both"], k * PERIOD_NS) for k in range(3)]
    state, _ = _run(component, images)
    assert state.tracking_of("head").frames_since_full == 2  # frames 1 and 2 searched ROIs


def test_build_from_cli_config_and_bad_scenario() -> None:
    built = build_component(
        "components.vision.component:VisionComponent",
        {"scenario": SCENARIO, "detector": {"decimation": 1}},
    )
    validate_spec(built.spec)
    assert isinstance(built, VisionComponent)
    assert built.config.detector.decimation == 1
    with pytest.raises(ComponentError, match="no_such_file"):
        VisionComponent(VisionComponentConfig(scenario="no_such_file.toml"))
