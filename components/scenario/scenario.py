"""The `Scenario`: one validated, immutable description of a task, read by every component."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from components.robot_model import ExtraFrame, RobotSpec, tiago_spec
from components.scenario.faults import Faults
from components.scenario.geometry import matrix_tuple
from components.scenario.objects import Obstacle, Part, TagPlacement, Tool
from components.scenario.settings import CameraSettings, RobotSettings, Timing


@dataclass(frozen=True)
class Scenario:
    """A task: robot, tool, part, obstacles, camera, timing and faults.

    Attributes:
        name: Scenario name.
        description: Free text.
        source: The file it was loaded from (as given).
        robot: The robot, its start pose and named postures.
        timing: Physics step and control rate.
        camera: The head camera.
        tool: The tool held in the hand (nominal placement).
        part: The workpiece.
        obstacles: Static boxes (the part's stand, ...).
        faults: Fault ranges, sampled per seed by the simulator.
    """

    name: str
    description: str
    source: str
    robot: RobotSettings
    timing: Timing
    camera: CameraSettings
    tool: Tool
    part: Part
    obstacles: tuple[Obstacle, ...]
    faults: Faults

    def T_holder_tip(self) -> npt.NDArray[np.float64]:
        """Nominal tool-tip frame in the holder frame, 4x4."""
        return self.tool.pose_in_holder.matrix() @ self.tool.bit.T_tool_tip()

    def robot_spec(self) -> RobotSpec:
        """The robot with the nominal tool frames added on the holder frame.

        Frames added: ``<tool>`` (the tool frame), ``<tool>_tip`` (the bit's end, z along the
        bit) and ``<tool>_tag_<id>`` for every tag on the tool. Planner, controller and
        simulator all build the robot from this one spec.
        """
        T_holder_tool = self.tool.pose_in_holder.matrix()
        holder = self.tool.holder_frame
        frames = [
            ExtraFrame(self.tool.name, holder, matrix_tuple(T_holder_tool)),
            ExtraFrame(self.tool.tip_frame, holder, matrix_tuple(self.T_holder_tip())),
        ]
        frames += [
            ExtraFrame(
                f"{self.tool.name}_tag_{tag.id}",
                holder,
                matrix_tuple(T_holder_tool @ tag.pose.matrix()),
            )
            for tag in self.tool.tags
        ]
        return tiago_spec(extra_frames=tuple(frames))

    def tag_map(self) -> dict[int, TagPlacement]:
        """Every tag of the scenario: id -> object, size and pose on the object."""
        placements = [
            TagPlacement(tag.id, self.part.name, tag.size_m, matrix_tuple(tag.pose.matrix()))
            for tag in self.part.tags
        ]
        placements += [
            TagPlacement(tag.id, self.tool.name, tag.size_m, matrix_tuple(tag.pose.matrix()))
            for tag in self.tool.tags
        ]
        return {p.tag_id: p for p in placements}
