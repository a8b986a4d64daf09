"""AprilTag (36h11) textures generated with OpenCV, written as textured quad meshes (OBJ).

Measured pitfalls of SAPIEN 3.0.3 behind these choices: a texture on a box maps each face to
a patch of a cube-net layout (a tag on a box face shows only a fragment), so tags are quad
meshes with their own UVs; a greyscale PNG loads fully transparent, so textures are RGB.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

TAG_CELLS = 8  # 36h11: 6 x 6 data cells + 1 black border cell on each side
MARGIN_CELLS = 1  # white margin around the black border, in cells
CELL_PX = 16


def tag_dictionary() -> cv2.aruco.Dictionary:
    """OpenCV's AprilTag 36h11 dictionary."""
    return cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_APRILTAG_36h11)


def tag_image(tag_id: int, cell_px: int = CELL_PX) -> npt.NDArray[np.uint8]:
    """The tag with its white margin, as an RGB image.

    Args:
        tag_id: 36h11 id.
        cell_px: Pixels per tag cell.

    Returns:
        (n, n, 3) uint8 with n = (8 + 2 * margin) * cell_px; row 0 is the tag's top.
    """
    side = TAG_CELLS * cell_px
    marker = cv2.aruco.generateImageMarker(tag_dictionary(), tag_id, side)
    pad = MARGIN_CELLS * cell_px
    framed = cv2.copyMakeBorder(marker, pad, pad, pad, pad, cv2.BORDER_CONSTANT, value=255)
    return np.ascontiguousarray(np.repeat(framed[:, :, None], 3, axis=2), dtype=np.uint8)


def quad_side_m(tag_size_m: float) -> float:
    """Edge of the textured quad (black border + white margin), in metres."""
    return tag_size_m * (TAG_CELLS + 2 * MARGIN_CELLS) / TAG_CELLS


def write_tag_mesh(tag_id: int, tag_size_m: float, folder: Path) -> Path:
    """Write a textured quad OBJ (+ MTL + RGB PNG) of a tag, facing +z, centred.

    Args:
        tag_id: 36h11 id.
        tag_size_m: Black-border edge, in metres.
        folder: Where to write the three files.

    Returns:
        The OBJ file. Quad frame = tag frame: x right, y up in the tag image, z out.
    """
    stem = f"tag36h11_{tag_id}_{round(tag_size_m * 1e6)}um"
    png, mtl, obj = (folder / f"{stem}.{ext}" for ext in ("png", "mtl", "obj"))
    cv2.imwrite(str(png), cv2.cvtColor(tag_image(tag_id), cv2.COLOR_RGB2BGR))
    mtl.write_text(f"newmtl tag\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\nd 1\nillum 1\nmap_Kd {png.name}\n")
    h = quad_side_m(tag_size_m) / 2
    obj.write_text(
        f"mtllib {mtl.name}\n"
        f"v {-h} {-h} 0\nv {h} {-h} 0\nv {h} {h} 0\nv {-h} {h} 0\n"
        "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nvn 0 0 1\n"
        "usemtl tag\nf 1/1/1 2/2/1 3/3/1\nf 1/1/1 3/3/1 4/4/1\n"
    )
    return obj
