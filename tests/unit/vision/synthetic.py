"""Synthetic images of AprilTag 36h11 tags with exact ground truth (test and benchmark support).

Pixel conventions:
    * Image coordinates follow OpenCV: the centre of pixel (col, row) is at (col, row), so the
      pixel covers [col - 0.5, col + 0.5]. The intrinsics K are in that convention.
    * Texture coordinates are "corner" coordinates: texel i covers [i, i + 1].

A tag texture holds the marker (8 x 8 cells: 6 x 6 data bits and the 1-cell black border) and a
white margin of ``margin_cells`` cells around it. The tag frame has its origin at the marker centre,
x right and y up in the tag image, z out of the face; the tag size is the edge length of the black
border. The scene is rendered ``supersample`` times larger with bilinear texture sampling and then
area-averaged, so edges are anti-aliased and the projected black-border corners are the exact
ground truth.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt

CELL_TEXELS = 16  # texture texels per tag cell
MARKER_CELLS = 8  # 6 data cells + 2 border cells

_DICT = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)


@dataclass(frozen=True)
class PinholeCamera:
    """A distortion-free pinhole camera in OpenCV convention."""

    K: npt.NDArray[np.float64]  # (3, 3)
    width_px: int
    height_px: int


def default_camera(
    width_px: int = 640, height_px: int = 480, hfov_deg: float = 60.0
) -> PinholeCamera:
    """A camera with square pixels and the principal point at the image centre."""
    f = 0.5 * width_px / np.tan(np.radians(hfov_deg) / 2.0)
    K = np.array(
        [[f, 0.0, (width_px - 1) / 2.0], [0.0, f, (height_px - 1) / 2.0], [0.0, 0.0, 1.0]]
    )
    return PinholeCamera(K=K, width_px=width_px, height_px=height_px)


def rotation(axis: npt.ArrayLike, angle_rad: float) -> npt.NDArray[np.float64]:
    """Rotation matrix (3, 3) about ``axis`` by ``angle_rad``."""
    rvec = np.asarray(axis, dtype=np.float64)
    rvec = rvec / np.linalg.norm(rvec) * angle_rad
    return np.asarray(cv2.Rodrigues(rvec)[0], dtype=np.float64)


def transform(R: npt.ArrayLike, t: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Homogeneous transform (4, 4) from a rotation (3, 3) and a translation (3,)."""
    T = np.eye(4)
    T[:3, :3] = np.asarray(R, dtype=np.float64)
    T[:3, 3] = np.asarray(t, dtype=np.float64)
    return T


def facing_camera(
    distance_m: float, tilt_axis: npt.ArrayLike = (0.0, 1.0, 0.0), tilt_rad: float = 0.0,
    offset_m: npt.ArrayLike = (0.0, 0.0),
) -> npt.NDArray[np.float64]:
    """T_cam_tag of a tag facing the camera at ``distance_m``, tilted about a tag-frame axis.

    The tag's z axis points to the camera, its y axis up in the image (camera -y).
    """
    R_cam_facing = np.diag([1.0, -1.0, -1.0])
    R = R_cam_facing @ rotation(tilt_axis, tilt_rad)
    off = np.asarray(offset_m, dtype=np.float64)
    return transform(R, [off[0], off[1], distance_m])


def tag_texture(tag_id: int, margin_cells: float = 1.0) -> npt.NDArray[np.uint8]:
    """Greyscale texture of one tag with a white margin; (n, n) uint8."""
    marker = _DICT.generateImageMarker(tag_id, MARKER_CELLS * CELL_TEXELS, borderBits=1)
    margin = round(margin_cells * CELL_TEXELS)
    framed = cv2.copyMakeBorder(marker, margin, margin, margin, margin, cv2.BORDER_CONSTANT,
                                value=255)
    return np.asarray(framed, dtype=np.uint8)


def tag_corners_3d(size_m: float) -> npt.NDArray[np.float64]:
    """Black-border corners in the tag frame, cv2.aruco order (TL, TR, BR, BL); (4, 3)."""
    h = size_m / 2.0
    return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])


def project(
    camera: PinholeCamera, T_cam_obj: npt.NDArray[np.float64], points: npt.NDArray[np.float64]
) -> npt.NDArray[np.float64]:
    """Project object-frame points (n, 3) to pixels (n, 2), OpenCV convention."""
    p = (T_cam_obj[:3, :3] @ points.T).T + T_cam_obj[:3, 3]
    uvw = (camera.K @ p.T).T
    return uvw[:, :2] / uvw[:, 2:3]


def textured_background(
    camera: PinholeCamera, rng: np.random.Generator, mean: float = 128.0, contrast: float = 40.0
) -> npt.NDArray[np.float64]:
    """Smooth random grey texture (h, w) float64 in grey levels."""
    h, w = camera.height_px, camera.width_px
    coarse = rng.normal(0.0, 1.0, size=(h // 8 + 2, w // 8 + 2))
    smooth = cv2.resize(coarse, (w + 16, h + 16), interpolation=cv2.INTER_CUBIC)[8:8 + h, 8:8 + w]
    fine = cv2.GaussianBlur(rng.normal(0.0, 1.0, size=(h, w)), (0, 0), 1.5)
    img = mean + contrast * (0.7 * smooth + 0.6 * fine)
    return np.clip(img, 0.0, 255.0)


@dataclass(frozen=True)
class PlanarTexture:
    """A greyscale texture lying on the z = 0 plane of a frame.

    ``texel_size_m`` is the side of one texel; texel (0, 0) is top-left, the texture centre is at
    the frame origin plus ``centre_m`` (x, y), with x right and y up in the texture image.
    """

    image: npt.NDArray[np.uint8]  # (n, m)
    texel_size_m: float
    centre_m: tuple[float, float] = (0.0, 0.0)


def tag_planar_texture(tag_id: int, size_m: float, margin_cells: float = 1.0) -> PlanarTexture:
    """Planar texture of a tag whose black border is ``size_m`` wide, centred on its frame."""
    return PlanarTexture(tag_texture(tag_id, margin_cells), size_m / (MARKER_CELLS * CELL_TEXELS))


def _texture_to_plane(tex: PlanarTexture) -> npt.NDArray[np.float64]:
    """Affine map (3, 3): texture corner coordinates -> plane (x, y, 1)."""
    h, w = tex.image.shape
    s = tex.texel_size_m
    cx, cy = tex.centre_m
    return np.array([[s, 0.0, cx - s * w / 2.0], [0.0, -s, cy + s * h / 2.0], [0.0, 0.0, 1.0]])


def _composite(
    canvas: npt.NDArray[np.float32], tex: PlanarTexture, T_cam_plane: npt.NDArray[np.float64],
    K_hr: npt.NDArray[np.float64],
) -> None:
    """Draw ``tex`` into the supersampled ``canvas`` in place (painter's algorithm)."""
    if T_cam_plane[2, 2] >= 0.0:  # plane normal points away from the camera: back face
        return
    H_plane = K_hr @ T_cam_plane[:3, [0, 1, 3]]
    # texel index coordinates (centre at integers) -> corner coordinates: +0.5
    M = H_plane @ _texture_to_plane(tex) @ np.array([[1, 0, 0.5], [0, 1, 0.5], [0, 0, 1.0]])
    size = (canvas.shape[1], canvas.shape[0])
    src = tex.image.astype(np.float32)
    warped = cv2.warpPerspective(src, M, size, flags=cv2.INTER_LINEAR,
                                 borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
    mask = cv2.warpPerspective(np.ones_like(src), M, size, flags=cv2.INTER_LINEAR,
                               borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
    canvas *= 1.0 - mask
    canvas += warped


@dataclass(frozen=True)
class Scene:
    """Textured planes posed in the camera frame, drawn in order over a background."""

    background: npt.NDArray[np.float64]  # (h, w) grey levels
    planes: tuple[tuple[PlanarTexture, npt.NDArray[np.float64]], ...] = ()  # (texture, T_cam_plane)


def render(camera: PinholeCamera, scene: Scene, supersample: int = 4) -> npt.NDArray[np.float64]:
    """Render the scene; returns (h, w) float64 grey levels, not yet quantised."""
    s = supersample
    # low-res x -> high-res index a = s * x + (s - 1) / 2
    S = np.array([[s, 0.0, (s - 1) / 2.0], [0.0, s, (s - 1) / 2.0], [0.0, 0.0, 1.0]])
    K_hr = S @ camera.K
    h, w = camera.height_px, camera.width_px
    canvas = np.asarray(cv2.resize(scene.background.astype(np.float32), (w * s, h * s),
                                   interpolation=cv2.INTER_NEAREST), dtype=np.float32)
    for tex, T in scene.planes:
        _composite(canvas, tex, T, K_hr)
    return canvas.reshape(h, s, w, s).mean(axis=(1, 3)).astype(np.float64)


def finish(
    image: npt.NDArray[np.float64], rng: np.random.Generator | None = None,
    noise_sigma: float = 0.0, blur_sigma_px: float = 0.0,
) -> npt.NDArray[np.uint8]:
    """Blur, add Gaussian noise (grey levels) and quantise to uint8."""
    img = image
    if blur_sigma_px > 0.0:
        img = cv2.GaussianBlur(img, (0, 0), blur_sigma_px)
    if noise_sigma > 0.0:
        assert rng is not None, "noise needs a generator"
        img = img + rng.normal(0.0, noise_sigma, size=img.shape)
    return np.clip(np.rint(img), 0, 255).astype(np.uint8)


@dataclass(frozen=True)
class TagSpec:
    """One tag on an object: id, black-border size and pose in the object frame."""

    tag_id: int
    size_m: float
    T_object_tag: npt.NDArray[np.float64]  # (4, 4)


def plate_tags(size_m: float = 0.06, spacing_m: float = 0.16, ids: tuple[int, ...] = (3, 7),
               ) -> tuple[TagSpec, ...]:
    """Tags in a row along the object's x axis, spaced ``spacing_m``, facing +z of the object."""
    n = len(ids)
    xs = (np.arange(n) - (n - 1) / 2.0) * spacing_m
    return tuple(TagSpec(i, size_m, transform(np.eye(3), [x, 0.0, 0.0])) for i, x in zip(ids, xs,
                                                                                    strict=True))


def object_scene(
    camera: PinholeCamera, tags: tuple[TagSpec, ...], T_cam_object: npt.NDArray[np.float64],
    rng: np.random.Generator, plate_size_m: tuple[float, float] | None = (0.40, 0.16),
) -> tuple[Scene, dict[int, npt.NDArray[np.float64]]]:
    """A grey plate carrying ``tags`` at ``T_cam_object``; returns the scene and true corners.

    True corners map tag id -> (4, 2) pixels in cv2.aruco order.
    """
    planes: list[tuple[PlanarTexture, npt.NDArray[np.float64]]] = []
    if plate_size_m is not None:
        px = 0.005
        plate = np.full((round(plate_size_m[1] / px), round(plate_size_m[0] / px)), 170, np.uint8)
        planes.append((PlanarTexture(plate, px), T_cam_object))
    truth: dict[int, npt.NDArray[np.float64]] = {}
    for spec in tags:
        T_cam_tag = T_cam_object @ spec.T_object_tag
        planes.append((tag_planar_texture(spec.tag_id, spec.size_m), T_cam_tag))
        truth[spec.tag_id] = project(camera, T_cam_tag, tag_corners_3d(spec.size_m))
    return Scene(textured_background(camera, rng), tuple(planes)), truth


def occlude(
    image: npt.NDArray[np.float64], polygon_px: npt.NDArray[np.float64], value: float = 90.0
) -> npt.NDArray[np.float64]:
    """Copy of ``image`` with the polygon (k, 2) in pixels filled with a flat grey."""
    out = image.copy()
    pts = np.round(polygon_px * 16).astype(np.int32).reshape(-1, 1, 2)
    cv2.fillPoly(out, [pts], color=float(value), lineType=cv2.LINE_AA, shift=4)
    return out


def checkerboard_texture(squares: int = 8, texels: int = 16) -> npt.NDArray[np.uint8]:
    """A squares x squares checkerboard, (squares * texels)^2 uint8."""
    ij = np.indices((squares, squares)).sum(axis=0) % 2
    return (np.kron(ij, np.ones((texels, texels))) * 255).astype(np.uint8)


def random_blocks_texture(rng: np.random.Generator, cells: int = 24, texels: int = 8,
                          ) -> npt.NDArray[np.uint8]:
    """Random black/white blocks (a QR-code-like clutter), (cells * texels)^2 uint8."""
    bits = rng.integers(0, 2, size=(cells, cells))
    return (np.kron(bits, np.ones((texels, texels))) * 255).astype(np.uint8)


def pose_error(
    T_est: npt.NDArray[np.float64], T_true: npt.NDArray[np.float64]
) -> tuple[float, float]:
    """Position error in millimetres and orientation error in degrees of T_est vs T_true."""
    pos_mm = float(np.linalg.norm(T_est[:3, 3] - T_true[:3, 3]) * 1e3)
    R = T_est[:3, :3].T @ T_true[:3, :3]
    c = np.clip((np.trace(R) - 1.0) / 2.0, -1.0, 1.0)
    return pos_mm, float(np.degrees(np.arccos(c)))
