"""Negatively scaled collision meshes written out as mirrored copies, for PhysX.

Talos's right arm reuses the left arm's meshes with ``scale="1 -1 1"``. PhysX (SAPIEN 3.0.3)
crashes (segfault in `scene.step()`) once such a reflected convex shape touches the table:
a run of the box-flip regrasp scenario died the step after its right forearm came to rest on
it. So the simulator loads each reflected collision mesh as a mirrored copy of the file
(vertices and normals reflected, triangle winding reversed: still outward) with the absolute
scale. The geometry is the same; the planner (coal) keeps the URDF's negative scales, which it
handles. Visual meshes are left as they are (the renderer copes, and images stay the same).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from sim.errors import SimError

_STL_RECORD = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attr", "<u2")])


def read_binary_stl(path: Path) -> tuple[bytes, np.ndarray]:
    """(80-byte header and count, the triangle records: ``normal``, ``vertices`` (3, 3)).

    Raises:
        SimError: If `path` is not a binary STL.
    """
    data = path.read_bytes()
    count = int(np.frombuffer(data, "<u4", 1, 80)[0]) if len(data) >= 84 else -1
    if count < 0 or len(data) != 84 + count * _STL_RECORD.itemsize:
        raise SimError(f"{path} is not a binary STL (the mirrored collision meshes must be)")
    return data[:84], np.frombuffer(data, _STL_RECORD, count, 84).copy()


def mirror_binary_stl(source: Path, target: Path, scale: tuple[float, ...]) -> None:
    """Write `source` (a binary STL) scaled by `scale` (3 factors, some negative) to `target`.

    Raises:
        SimError: If `source` is not a binary STL.
    """
    header, records = read_binary_stl(source)
    s = np.asarray(scale, dtype=np.float32)
    records["vertices"] *= s
    normals = records["normal"] / s  # normals transform by the inverse transpose
    records["normal"] = normals / np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    if np.prod(np.sign(s)) < 0:  # an odd number of reflections turns the faces inside out
        records["vertices"] = records["vertices"][:, ::-1]
    target.write_bytes(header + records.tobytes())


def unmirrored_collisions(urdf_text: str, folder: Path) -> str:
    """`urdf_text` with every collision mesh scaled negatively replaced by a mirrored copy
    written in `folder` (positive scale)."""
    root = ET.fromstring(urdf_text)
    written: dict[tuple[str, tuple[float, ...]], Path] = {}
    for collision in root.iter("collision"):
        for mesh in collision.iter("mesh"):
            scale = tuple(float(x) for x in mesh.get("scale", "1 1 1").split())
            if len(scale) != 3 or min(scale) >= 0.0:
                continue
            source = mesh.get("filename", "")
            key = (source, scale)
            if key not in written:
                written[key] = folder / f"mirrored_{len(written)}_{Path(source).stem}.stl"
                mirror_binary_stl(Path(source), written[key], scale)
            mesh.set("filename", str(written[key]))
            mesh.set("scale", "1 1 1")
    return ET.tostring(root, encoding="unicode")
