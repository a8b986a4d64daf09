"""The task controller: measured q + plan reference + vision → bounded command and task errors.

A `TaskController` holds read-only resources (robot model, task levels, limit tables). Its
`compute_command` is a pure function of (state, inputs): whatever changes future commands —
the configuration history and the last measurement with its image-time configuration — is in
the `ControllerState` it takes and returns. What it keeps between ticks besides are caches
whose hits give exactly what a recomputation would (PIQP solvers, SE3 forms of the held
measurement): they make a tick cheaper, never different.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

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
from components.controller.hqp import HqpLevel, HqpWorkspace, solve_hqp
from components.controller.limits import build_limit_tables, compute_command_bounds
from components.controller.tasks import Reference, RelativePoseTask, Task, TaskTerms
from components.robot_model import RobotModel

FloatArray = npt.NDArray[np.float64]


class _TaskRows(NamedTuple):
    """Where a task's rows go in its level, and what the QP and the report need of them.

    Tasks are read-only once built, so their weights and row groups are read once here.
    """

    task: Task
    rows: slice  # in the level's (A, b)
    weights: FloatArray | None  # (m,); None when every weight is 1 (nothing to multiply)
    linear_rows: slice | tuple[int, ...]  # a slice where the rows are consecutive
    angular_rows: slice | tuple[int, ...]


def _as_slice(rows: tuple[int, ...]) -> slice | tuple[int, ...]:
    """`rows` as a slice when they are consecutive (every task's are, so far), else as is."""
    start = rows[0] if rows else 0
    if rows == tuple(range(start, start + len(rows))):
        return slice(start, start + len(rows))
    return rows


def _norm(values: list[float], rows: slice | tuple[int, ...]) -> float:
    """Euclidean norm of values[rows]."""
    if isinstance(rows, slice):
        return math.hypot(*values[rows])
    return math.hypot(*[values[i] for i in rows])


def _level_layout(level: Sequence[Task]) -> tuple[int, tuple[_TaskRows, ...]]:
    """Row count of a level and the rows of each of its tasks."""
    out, start = [], 0
    for task in level:
        weights = np.array(task.row_weights, dtype=np.float64)
        out.append(
            _TaskRows(
                task,
                slice(start, start + task.dim),
                None if np.all(weights == 1.0) else weights,
                _as_slice(tuple(task.linear_rows)),
                _as_slice(tuple(task.angular_rows)),
            )
        )
        start += task.dim
    return start, tuple(out)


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
        self._input_shapes = ((robot.model.nq,), (robot.model.nq,), (robot.model.nv,))
        self._u_columns = np.array(self.space.v_index, dtype=np.intp)
        # None when u is all of v (a free flyer): the Jacobians need no column selection
        every_column = np.array_equal(self._u_columns, np.arange(self.space.nv))
        self._restricted_columns = None if every_column else self._u_columns
        self._joint_u = np.array(self.space.joint_index, dtype=np.intp)
        self._base_u = np.array(self.space.base_index, dtype=np.intp)
        self._layouts = tuple(_level_layout(level) for level in self.levels)
        self._entries = tuple(entry for _, layout in self._layouts for entry in layout)
        self._workspace = HqpWorkspace()
        # correction tuple of a held measurement -> its SE3, by task (see `_propagate`)
        self._corrections: dict[str, tuple[tuple[float, ...], pin.SE3]] = {}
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
            reference: Plan at now: q_ref, v_ref, fixed references (its `measurements` are
                replaced by the propagated `measurements` argument).
            measurements: New vision measurements (relative poses with their image time).
            now_ns: Simulation time of q.

        Returns:
            The new state and the command; the command is inside the velocity and position
            bounds whatever the inputs (a zero command if an input is not finite).

        Raises:
            ShapeMismatch: If q or the reference do not fit the model.
        """
        self._check_shapes(q, reference)
        inputs = np.concatenate((q, reference.q, reference.v))
        if np.count_nonzero(np.isfinite(inputs)) != inputs.shape[0]:  # cheaper than all()
            return state, self._zero_command("invalid_input")
        history = push_configuration(state.history, now_ns, q, self.config.history_ns)
        held = self._absorb(state.measurements, history, measurements, now_ns)
        # every field anew (dataclasses.replace costs twice as much per tick)
        state = ControllerState(history=history, measurements=held)
        measured = self._propagate(held, q, now_ns)
        reference = Reference(reference.q, reference.v, measured, reference.fixed)
        rows, terms = self.assemble_levels(q, reference)
        bounds = compute_command_bounds(self._tables, q, self.config.limits)
        result = solve_hqp(rows, bounds, self.config.hqp, self._workspace)
        u = result.u
        v = np.zeros(self.space.nv)
        v[self._u_columns] = u
        return state, Command(
            joint_velocities=u.take(self._joint_u),
            base_twist=u.take(self._base_u),
            u=u,
            v=v,
            errors=self._errors(terms, measured),
            status="qp_failed" if result.failed_levels else "ok",
            qp_solves=result.qp_solves,
        )

    def _check_shapes(self, q: FloatArray, reference: Reference) -> None:
        shapes = tuple(getattr(a, "shape", None) for a in (q, reference.q, reference.v))
        if shapes == self._input_shapes:
            return  # arrays of the right shapes: the usual case, without np.shape's calls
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
        if not measurements:
            return held  # already one per task, sorted by task name
        by_task, changed = {h.task: h for h in held}, False
        for m in measurements:
            if m.task not in self._measured:
                continue  # not for this controller
            previous = by_task.get(m.task)
            if m.stamp_ns > now_ns or (previous is not None and m.stamp_ns <= previous.stamp_ns):
                continue  # from the future, or not newer (the same image, every tick)
            T = np.asarray(m.T_target_frame, dtype=np.float64)
            if T.shape != (4, 4) or not np.all(np.isfinite(T)):
                continue  # unusable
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
            changed = True
        if not changed:
            return held
        return tuple(by_task[name] for name in sorted(by_task))

    def _propagate(
        self, held: tuple[HeldMeasurement, ...], q: FloatArray, now_ns: int
    ) -> dict[str, pin.SE3]:
        """Measurements propagated to now (delay compensation), for those not too old."""
        out = {}
        for h in held:
            if now_ns - h.stamp_ns > self.config.max_measurement_age_ns:
                continue
            T_model_now = self._measured[h.task].compute_model_pose(self.robot, q)
            # = compensate_delay(T_meas(img), T_model(q_img), T_model(q_now))
            out[h.task] = self._correction(h) * T_model_now
        return out

    def _correction(self, held: HeldMeasurement) -> pin.SE3:
        """`held.correction` as an SE3, converted once per measurement, not once per tick.

        The cache keeps the tuple it was built from, so an identity check proves a hit (the
        tuple cannot be freed and its id reused while it is kept here).
        """
        cached = self._corrections.get(held.task)
        if cached is not None and cached[0] is held.correction:
            return cached[1]
        correction = pin.SE3(np.array(held.correction).reshape(4, 4))
        self._corrections[held.task] = (held.correction, correction)
        return correction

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
        robot, columns, nu = self.robot, self._restricted_columns, self.space.nu
        for k, (m, layout) in enumerate(self._layouts):
            if len(layout) == 1:  # the usual case: no stacking
                (entry,) = layout
                terms = entry.task.compute_terms(robot, q, reference)
                A, b = terms.jacobian, terms.desired_rate
                if columns is not None:
                    A = A.take(columns, axis=1)
                if entry.weights is not None:  # not in place: A may be the terms' Jacobian
                    A, b = A * entry.weights[:, None], entry.weights * b
                all_terms.append((k, entry.task, terms))
                rows.append(HqpLevel(A, b))
                continue
            A, b = np.empty((m, nu)), np.empty(m)
            for entry in layout:
                terms = entry.task.compute_terms(robot, q, reference)
                J = terms.jacobian
                A[entry.rows] = J if columns is None else J.take(columns, axis=1)
                b[entry.rows] = terms.desired_rate
                if entry.weights is not None:
                    A[entry.rows] *= entry.weights[:, None]
                    b[entry.rows] *= entry.weights
                all_terms.append((k, entry.task, terms))
            rows.append(HqpLevel(A, b))
        return rows, all_terms

    def _errors(
        self, terms: list[tuple[int, Task, TaskTerms]], measured: dict[str, pin.SE3]
    ) -> tuple[TaskError, ...]:
        out = []
        for (k, task, t), entry in zip(terms, self._entries, strict=True):
            e = t.error.tolist()
            out.append(
                TaskError(
                    task.name,
                    k,
                    tuple(e),
                    _norm(e, entry.linear_rows),
                    _norm(e, entry.angular_rows),
                    "measured" if task.name in measured else "model",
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
