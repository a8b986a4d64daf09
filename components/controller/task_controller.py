"""The task controller: measured q + plan reference + vision → bounded command and task errors.

A `TaskController` holds read-only resources (robot model, task levels, limit tables). Its
`compute_command` is a pure function of (state, inputs): whatever changes future commands —
the configuration history and the last measurement with its image-time configuration — is in
the `ControllerState` it takes and returns.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from components.controller.command import (
    Command,
    ControllerConfig,
    ControllerState,
    HeldMeasurement,
    Measurement,
    TaskError,
)
from components.controller.control_space import ControlSpace
from components.controller.delay import configuration_at, push_configuration
from components.controller.errors import InvalidControllerConfig, ShapeMismatch
from components.controller.hqp import HqpLevel, solve_hqp
from components.controller.limits import build_limit_tables, compute_command_bounds
from components.controller.tasks import Reference, RelativePoseTask, Task, TaskTerms
from components.robot_model import RobotModel

FloatArray = npt.NDArray[np.float64]


class TaskController:
    """A hierarchy of tasks for one robot, turned into commands tick by tick."""

    def __init__(
        self,
        robot: RobotModel,
        levels: Sequence[Sequence[Task]],
        config: ControllerConfig | None = None,
    ) -> None:
        """Build the controller.

        Args:
            robot: Robot model the tasks were built for.
            levels: Tasks by priority level, highest first (e.g. from `build_controller`).
            config: Settings; defaults when None.

        Raises:
            InvalidControllerConfig: On duplicate task names or an empty hierarchy.
        """
        self.robot = robot
        self.config = config or ControllerConfig()
        self.levels = tuple(tuple(level) for level in levels)
        names = [t.name for level in self.levels for t in level]
        if not names or len(set(names)) != len(names):
            raise InvalidControllerConfig(f"task names must be unique and non-empty: {names}")
        self.space = ControlSpace.from_robot(robot, self.config.drive)
        self._tables = build_limit_tables(robot, self.space, self.config.limits)
        self._u_columns = np.array(self.space.v_index, dtype=np.intp)
        self._measured: dict[str, RelativePoseTask] = {
            t.name: t
            for level in self.levels
            for t in level
            if isinstance(t, RelativePoseTask) and t.measured
        }

    def initial_state(self) -> ControllerState:
        """State before the first tick (no history, no measurement)."""
        return ControllerState()

    def compute_command(
        self,
        state: ControllerState,
        q: FloatArray,
        reference: Reference,
        measurements: Sequence[Measurement] = (),
        now_ns: int = 0,
    ) -> tuple[ControllerState, Command]:
        """One control tick.

        Args:
            state: State returned by the previous tick (or `initial_state()`).
            q: Measured configuration (encoders + odometry), (nq,).
            reference: Plan at now: q_ref, v_ref (its `measurements` field is ignored).
            measurements: New vision measurements (relative poses with their image time).
            now_ns: Simulation time of q.

        Returns:
            The new state and the command; the command is inside the velocity and position
            bounds whatever the inputs (a zero command if an input is not finite).

        Raises:
            ShapeMismatch: If q or the reference do not fit the model.
        """
        self._check_shapes(q, reference)
        if not (
            np.all(np.isfinite(q))
            and np.all(np.isfinite(reference.q))
            and np.all(np.isfinite(reference.v))
        ):
            return state, self._zero_command("invalid_input")
        history = push_configuration(state.history, now_ns, q, self.config.history_ns)
        held = self._absorb(state.measurements, history, measurements, now_ns)
        state = replace(state, history=history, measurements=held)
        measured = self._propagate(held, q, now_ns)
        reference = Reference(reference.q, reference.v, measured)
        rows, terms = self.assemble_levels(q, reference)
        bounds = compute_command_bounds(self._tables, q, self.config.limits)
        result = solve_hqp(rows, bounds, self.config.hqp)
        v = self.space.to_velocity(result.u)
        return state, Command(
            joint_velocities=result.u[list(self.space.joint_index)],
            base_twist=result.u[list(self.space.base_index)],
            u=result.u,
            v=v,
            errors=self._errors(terms, measured),
            status="qp_failed" if result.failed_levels else "ok",
            qp_solves=result.qp_solves,
        )

    def _check_shapes(self, q: FloatArray, reference: Reference) -> None:
        model = self.robot.model
        for what, array, size in (
            ("q", q, model.nq),
            ("reference.q", reference.q, model.nq),
            ("reference.v", reference.v, model.nv),
        ):
            if np.shape(array) != (size,):
                raise ShapeMismatch(what, (size,), np.shape(array))

    def _absorb(
        self,
        held: tuple[HeldMeasurement, ...],
        history: tuple,
        measurements: Sequence[Measurement],
        now_ns: int,
    ) -> tuple[HeldMeasurement, ...]:
        """Keep, per measured task, the newest usable measurement with q at its image time."""
        by_task = {h.task: h for h in held}
        for m in measurements:
            T = np.asarray(m.T_target_frame, dtype=np.float64)
            if m.task not in self._measured or T.shape != (4, 4) or not np.all(np.isfinite(T)):
                continue  # not for this controller, or unusable
            previous = by_task.get(m.task)
            if m.stamp_ns > now_ns or (previous is not None and m.stamp_ns <= previous.stamp_ns):
                continue
            q_image = configuration_at(self.robot.model, history, m.stamp_ns)
            if q_image is None:
                continue
            T_model_image = self._measured[m.task].compute_model_pose(self.robot, q_image)
            correction = pin.SE3(T) * T_model_image.inverse()
            by_task[m.task] = HeldMeasurement(
                task=m.task,
                stamp_ns=int(m.stamp_ns),
                T_target_frame=tuple(T.ravel().tolist()),
                q_image=tuple(q_image.tolist()),
                correction=tuple(correction.homogeneous.ravel().tolist()),
            )
        return tuple(by_task[name] for name in sorted(by_task))

    def _propagate(
        self, held: tuple[HeldMeasurement, ...], q: FloatArray, now_ns: int
    ) -> dict[str, FloatArray]:
        """Measurements propagated to now (delay compensation), for those not too old."""
        out = {}
        for h in held:
            if now_ns - h.stamp_ns > self.config.max_measurement_age_ns:
                continue
            correction = pin.SE3(np.array(h.correction).reshape(4, 4))
            T_model_now = self._measured[h.task].compute_model_pose(self.robot, q)
            # = compensate_delay(T_meas(img), T_model(q_img), T_model(q_now))
            out[h.task] = (correction * T_model_now).homogeneous
        return out

    def assemble_levels(
        self, q: FloatArray, reference: Reference
    ) -> tuple[list[HqpLevel], list[tuple[int, Task, TaskTerms]]]:
        """Every task's terms at q and the QP rows of each level (weighted, in u columns).

        Args:
            q: Current configuration, (nq,).
            reference: Plan at now, with the (already propagated) measurements.

        Returns:
            One `HqpLevel` per level, and (level, task, terms) for each task.
        """
        rows, all_terms = [], []
        for k, level in enumerate(self.levels):
            A_blocks, b_blocks = [], []
            for task in level:
                terms = task.compute_terms(self.robot, q, reference)
                w = task.row_weights
                A_blocks.append(w[:, None] * terms.jacobian[:, self._u_columns])
                b_blocks.append(w * terms.desired_rate)
                all_terms.append((k, task, terms))
            rows.append(HqpLevel(np.vstack(A_blocks), np.concatenate(b_blocks)))
        return rows, all_terms

    def _errors(
        self, terms: list[tuple[int, Task, TaskTerms]], measured: dict[str, FloatArray]
    ) -> tuple[TaskError, ...]:
        out = []
        for k, task, t in terms:
            e = t.error.tolist()
            out.append(
                TaskError(
                    name=task.name,
                    level=k,
                    error=tuple(e),
                    linear_norm=math.sqrt(sum(e[i] * e[i] for i in task.linear_rows)),
                    angular_norm=math.sqrt(sum(e[i] * e[i] for i in task.angular_rows)),
                    source="measured" if task.name in measured else "model",
                )
            )
        return tuple(out)

    def _zero_command(self, status: str) -> Command:
        u = np.zeros(self.space.nu)
        return Command(
            joint_velocities=u[list(self.space.joint_index)],
            base_twist=u[list(self.space.base_index)],
            u=u,
            v=self.space.to_velocity(u),
            errors=(),
            status=status,
        )
