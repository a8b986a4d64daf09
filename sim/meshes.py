"""Small triangle meshes with per-face normals: extruded convex polygons and textured quads."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
import numpy.typing as npt


class Mesh(NamedTuple):
    """A triangle mesh with flat shading (vertices duplicated per face).

    Attributes:
        vertices: (n, 3) float32, in metres.
        triangles: (m, 3) uint32, counter-clockwise seen from outside.
        normals: (n, 3) float32, unit.
        uvs: (n, 2) float32 texture coordinates in [0, 1].
    """

    vertices: npt.NDArray[np.float32]
    triangles: npt.NDArray[np.uint32]
    normals: npt.NDArray[np.float32]
    uvs: npt.NDArray[np.float32]


def _assemble(faces: list[tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]]) -> Mesh:
    vertices, triangles, normals = [], [], []
    for polygon, normal in faces:  # polygon: (k, 3) convex, counter-clockwise about normal
        base = sum(len(v) for v in vertices)
        vertices.append(polygon)
        normals.append(np.repeat(normal[None, :], len(polygon), axis=0))
        triangles += [(base, base + i, base + i + 1) for i in range(1, len(polygon) - 1)]
    v = np.concatenate(vertices).astype(np.float32)
    return Mesh(
        v,
        np.asarray(triangles, dtype=np.uint32),
        np.concatenate(normals).astype(np.float32),
        np.zeros((len(v), 2), dtype=np.float32),
    )


def prism(polygon_xy: npt.ArrayLike, z_min: float, z_max: float) -> Mesh:
    """Extrude a convex polygon of the xy plane between two heights.

    Args:
        polygon_xy: (k, 2) convex polygon, counter-clockwise, in metres.
        z_min: Bottom face height, in metres.
        z_max: Top face height, in metres.

    Returns:
        The closed prism mesh.
    """
    p = np.asarray(polygon_xy, dtype=np.float64)
    k = len(p)
    bottom = np.column_stack([p, np.full(k, z_min)])
    top = np.column_stack([p, np.full(k, z_max)])
    faces = [(top, np.array([0.0, 0.0, 1.0])), (bottom[::-1], np.array([0.0, 0.0, -1.0]))]
    for i in range(k):
        j = (i + 1) % k
        edge = p[j] - p[i]
        normal = np.array([edge[1], -edge[0], 0.0]) / np.linalg.norm(edge)
        faces.append((np.array([bottom[i], bottom[j], top[j], top[i]]), normal))
    return _assemble(faces)


def textured_quad(half_width_m: float, half_height_m: float) -> Mesh:
    """A one-sided rectangle in the xy plane facing +z, UVs spanning the texture once.

    The texture's top-left pixel maps to (-w, +h): image right is +x, image up is +y.
    """
    w, h = half_width_m, half_height_m
    vertices = np.array([[-w, -h, 0.0], [w, -h, 0.0], [w, h, 0.0], [-w, h, 0.0]], np.float32)
    uvs = np.array([[0.0, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]], np.float32)
    normals = np.tile(np.array([0.0, 0.0, 1.0], np.float32), (4, 1))
    triangles = np.array([[0, 1, 2], [0, 2, 3]], np.uint32)
    return Mesh(vertices, triangles, normals, uvs)
