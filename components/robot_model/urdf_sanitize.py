"""Make a URDF loadable by every consumer, in code, at load time (never by editing files).

SAPIEN's loader rejects zero or non-positive-definite inertias (Tiago's base_footprint,
antennas, arm_tool_link, wrist_ft links, the hand's virtual links), throws on `<mimic>` tags
of joints it turns fixed, and does not resolve ``package://`` URIs. The same sanitised text is
given to pinocchio, so planner, controller and simulator load one and the same robot.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable
from pathlib import Path

from components.robot_model.paths import package_root

MIN_MASS_KG = 1e-3
MIN_INERTIA_KG_M2 = 1e-6


def _fix_inertial(link: ET.Element) -> None:
    inertial = link.find("inertial")
    if inertial is None:
        return
    mass = inertial.find("mass")
    if mass is not None and float(mass.get("value", "0")) < MIN_MASS_KG:
        mass.set("value", repr(MIN_MASS_KG))
    inertia = inertial.find("inertia")
    if inertia is None:
        return
    for axis in ("ixx", "iyy", "izz"):
        if float(inertia.get(axis, "0")) < MIN_INERTIA_KG_M2:
            inertia.set(axis, repr(MIN_INERTIA_KG_M2))
    # Off-diagonal terms of tiny links only make the matrix indefinite: drop them.
    diag = min(float(inertia.get(a, "0")) for a in ("ixx", "iyy", "izz"))
    if diag <= 10 * MIN_INERTIA_KG_M2:
        for axis in ("ixy", "ixz", "iyz"):
            inertia.set(axis, "0.0")


def _resolve_meshes(root: ET.Element, package_dir: Path) -> None:
    for mesh in root.iter("mesh"):
        filename = mesh.get("filename", "")
        if filename.startswith("package://"):
            relative = filename[len("package://") :].lstrip("/")
            mesh.set("filename", str(package_dir / relative))


def sanitize_urdf(
    urdf_text: str,
    *,
    fixed_joints: Iterable[str] = (),
    package_dir: Path | None = None,
) -> str:
    """Return a URDF every loader accepts, with the given joints turned fixed.

    Args:
        urdf_text: The original URDF.
        fixed_joints: Names of joints to make `fixed` (e.g. the hand's fingers: the tool is
            held rigidly). Their `<mimic>`, `<limit>` and `<dynamics>` tags are removed.
        package_dir: Folder that ``package://`` URIs resolve against; defaults to the
            example-robot-data installation.

    Returns:
        The sanitised URDF text.
    """
    root = ET.fromstring(urdf_text)
    fixed = set(fixed_joints)
    for joint in root.iter("joint"):
        if joint.get("name") in fixed:
            joint.set("type", "fixed")
        if joint.get("type") == "fixed":
            for tag in ("mimic", "limit", "dynamics", "axis", "safety_controller"):
                for child in joint.findall(tag):
                    joint.remove(child)
    for link in root.iter("link"):
        _fix_inertial(link)
    _resolve_meshes(root, package_dir or package_root())
    return ET.tostring(root, encoding="unicode")
