"""Collision checkers of the box flip, one per place of the box (on the table, in a hand).

The box is not a joint of the planning model: on the table it is a static shape at its
placement, and in a hand it is a shape on that hand's grasp frame (it moves with the
gripper, as the simulator's rigid grasp does). Each place gets its own `CollisionChecker`
(the Tiago checker, unchanged), built once:

* ``on_table:<placement>``: the box a world shape (group ``box``) at that placement; the
  ``approach`` mode takes no margin with it (a gripper comes to rest against its face);
* ``transit:<placement>``: the same world with a wider world margin, for free motions away
  from the box (they are not servoed, and the table may stand off its nominal pose);
* ``held:<gripper>:<handle>``: the box on the gripper's grasp frame, in group ``bit`` so that the
  ``approach`` mode (used on ``lift`` and ``place`` edges, where the box rests on or leaves
  the table) drops the box × table pair, and every other pair of the table takes no margin.
  The box is checked against every robot shape except the holding hands' (whose fingertips
  touch it by construction).

Self-collision pairs are the SRDF's (`srdf.srdf_self_collision_pairs`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.planner.collision import CollisionChecker, CollisionConfig, build_geometry
from components.planner.shapes import WORLD, Shape
from components.planner.srdf import srdf_self_collision_pairs
from components.robot_model import RobotModel, srdf_path
from components.robot_model.talos_grasp import grasp_frame_name, hand_link_prefix
from components.scenario.objects import MovableObject, Surface

BOX_SHAPE = "box"


def _rows(T: npt.ArrayLike) -> tuple[tuple[float, ...], ...]:
    return tuple(tuple(float(x) for x in row) for row in np.asarray(T, dtype=np.float64))


def _table(surface: Surface) -> Shape:
    return Shape(
        surface.name, "box", surface.size_m, WORLD, _rows(surface.pose.matrix()), surface.name
    )


def _checker(
    robot: RobotModel,
    model: pin.Model,
    shapes: Sequence[Shape],
    self_pairs: Sequence[tuple[str, str]],
    config: CollisionConfig,
) -> CollisionChecker:
    geom, groups = build_geometry(model, robot.collision_model, shapes)
    return CollisionChecker(model, geom, groups, self_pairs, config)


def table_checker(
    robot: RobotModel,
    model: pin.Model,
    box: MovableObject,
    surface: Surface,
    T_world_box: npt.NDArray[np.float64],
    robot_pairs: Sequence[tuple[str, str]],
    config: CollisionConfig,
) -> CollisionChecker:
    """The box lying on the table at `T_world_box` (4x4): both static."""
    shapes = (Shape(BOX_SHAPE, "box", box.size_m, WORLD, _rows(T_world_box), BOX_SHAPE),
              _table(surface))  # fmt: skip
    cfg = CollisionConfig(config.world_margin_m, config.self_margin_m, BOX_SHAPE)
    return _checker(robot, model, shapes, robot_pairs, cfg)


def held_checker(
    robot: RobotModel,
    model: pin.Model,
    box: MovableObject,
    surface: Surface,
    holder: str,
    T_grasp_box: npt.NDArray[np.float64],
    *,
    hands: Sequence[str],
    robot_pairs: Sequence[tuple[str, str]],
    config: CollisionConfig,
) -> CollisionChecker:
    """The box held on gripper `holder`'s grasp frame; `hands` (sides) touch it freely."""
    shape = Shape(BOX_SHAPE, "box", box.size_m, grasp_frame_name(holder), _rows(T_grasp_box),
                  "bit")  # fmt: skip
    skip = tuple(hand_link_prefix(side) for side in hands)
    extra = [
        (BOX_SHAPE, g.name)
        for g in robot.collision_model.geometryObjects
        if not g.name.startswith(skip)
    ]
    cfg = CollisionConfig(config.world_margin_m, config.self_margin_m, surface.name)
    return _checker(robot, model, (shape, _table(surface)), [*robot_pairs, *extra], cfg)


@dataclass(frozen=True, eq=False)
class PlacementCheckers:
    """Builds the checkers of any placement of the box (the task's two, and the intermediate
    placements a regrasp samples): ``on_table`` with the usual margins, ``transit`` with the
    free motions' wider world margin."""

    robot: RobotModel
    model: pin.Model
    box: MovableObject
    surface: Surface
    robot_pairs: tuple[tuple[str, str], ...]
    config: CollisionConfig
    transit_margin_m: float

    def at(self, T_world_box: npt.NDArray[np.float64], transit: bool = False) -> CollisionChecker:
        """The checker of the box lying at `T_world_box` (4x4)."""
        config = self.config
        if transit:
            config = CollisionConfig(self.transit_margin_m, config.self_margin_m)
        return table_checker(self.robot, self.model, self.box, self.surface, T_world_box,
                             self.robot_pairs, config)  # fmt: skip


def box_flip_checkers(
    robot: RobotModel,
    model: pin.Model,
    box: MovableObject,
    surface: Surface,
    placements: Mapping[str, npt.NDArray[np.float64]],
    holds: Mapping[str, tuple[str, npt.NDArray[np.float64], tuple[str, ...]]],
    config: CollisionConfig,
    transit_margin_m: float,
) -> tuple[dict[str, CollisionChecker], PlacementCheckers]:
    """Every checker, keyed ``on_table:<placement>``, ``transit:<placement>`` and
    ``held:<hold>``, and the builder of further placements' checkers.

    Args:
        placements: Placement name -> `T_world_box` (4x4).
        holds: Hold name -> (gripper carrying the box shape, `T_grasp_box` 4x4 in its grasp
            frame, the sides of every hand holding the box).
        transit_margin_m: World margin of the ``transit`` checkers.
    """
    pairs = srdf_self_collision_pairs(robot.model, robot.collision_model, srdf_path(robot))
    tables = PlacementCheckers(robot, model, box, surface, pairs, config, transit_margin_m)
    out = {f"on_table:{name}": tables.at(T) for name, T in placements.items()}
    out |= {f"transit:{name}": tables.at(T, transit=True) for name, T in placements.items()}
    for name, (gripper, T, hands) in holds.items():
        out[f"held:{name}"] = held_checker(
            robot, model, box, surface, gripper, T, hands=hands, robot_pairs=pairs, config=config
        )
    return out, tables
