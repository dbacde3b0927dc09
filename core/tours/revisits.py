"""Where a tour's true path comes back to a place, and how far odometry has drifted there.

A *revisit* is a moment when the robot's true position is within ``radius_m`` of where it
was at least ``min_separation_m`` of travel earlier. At each revisit, the dead-reckoned
relative pose between the two visits is compared with the true one: when that error is
metres and tens of degrees, a loop closure proposed from odometry distances alone is
unlikely to be found, which is what language has to fix.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from core.errors import SemanticMapsError
from core.tours.format import ScanMessage, TruePoseMessage
from core.tours.io import TourReader


@dataclass(frozen=True)
class Revisit:
    """One return to an earlier place: scan indices, times and the drift between them."""

    earlier_scan: int
    later_scan: int
    earlier_t: float
    later_t: float
    travelled_m: float
    true_gap_m: float
    relative_error_m: float
    relative_error_deg: float
    absolute_error_m: float


@dataclass(frozen=True)
class Trajectory:
    """Per scan: time, true pose (world) and odometry pose (odometry frame), shape (n, 3)."""

    t: np.ndarray
    true_poses: np.ndarray
    odom_poses: np.ndarray

    @property
    def travelled_m(self) -> np.ndarray:
        """True distance travelled up to each scan, shape (n,)."""
        steps = np.linalg.norm(np.diff(self.true_poses[:, :2], axis=0), axis=1)
        return np.concatenate([[0.0], np.cumsum(steps)])


def read_trajectory(path: str | Path) -> Trajectory:
    """Pair each scan's odometry pose with the true pose at (or nearest before) its time."""
    scan_t, odom, truth_t, truth = [], [], [], []
    with TourReader(path) as reader:
        for message in reader:
            if isinstance(message, ScanMessage) and message.odom is not None:
                scan_t.append(message.t)
                odom.append((message.odom.x, message.odom.y, message.odom.theta))
            elif isinstance(message, TruePoseMessage):
                truth_t.append(message.t)
                truth.append((message.x, message.y, message.theta))
    if not scan_t or not truth_t:
        raise SemanticMapsError(f"{path}: needs scans with odometry and true_pose messages")
    index = np.clip(np.searchsorted(truth_t, scan_t, side="right") - 1, 0, len(truth_t) - 1)
    return Trajectory(np.array(scan_t), np.array(truth)[index], np.array(odom))


def _relative(poses: np.ndarray, i: int, j: int) -> np.ndarray:
    """Pose of sample i in the frame of sample j: (dx, dy, dtheta)."""
    dx, dy = poses[i, :2] - poses[j, :2]
    c, s = math.cos(poses[j, 2]), math.sin(poses[j, 2])
    dtheta = math.remainder(poses[i, 2] - poses[j, 2], math.tau)
    return np.array([c * dx + s * dy, -s * dx + c * dy, dtheta])


def _align_odometry(trajectory: Trajectory) -> np.ndarray:
    """Odometry poses moved rigidly so the first one coincides with the first true pose."""
    start_odom, start_true = trajectory.odom_poses[0], trajectory.true_poses[0]
    rotation = start_true[2] - start_odom[2]
    c, s = math.cos(rotation), math.sin(rotation)
    xy = trajectory.odom_poses[:, :2] - start_odom[:2]
    aligned = np.empty_like(trajectory.odom_poses)
    aligned[:, 0] = start_true[0] + c * xy[:, 0] - s * xy[:, 1]
    aligned[:, 1] = start_true[1] + s * xy[:, 0] + c * xy[:, 1]
    aligned[:, 2] = trajectory.odom_poses[:, 2] + rotation
    return aligned


def find_revisits(
    trajectory: Trajectory,
    radius_m: float = 2.0,
    min_separation_m: float = 30.0,
    every_m: float = 25.0,
) -> list[Revisit]:
    """Returns to earlier places, in time order.

    Consecutive scans that revisit earlier places form a run (it ends when the robot has
    moved ``radius_m`` of travel without being near an earlier place). A run is reported
    where it starts (the loop closes there), then every ``every_m`` of travel along it (a
    path walked back the way it came keeps revisiting), and where it ends.
    """
    travelled = trajectory.travelled_m
    xy = trajectory.true_poses[:, :2]
    aligned = _align_odometry(trajectory)
    best: dict[int, tuple[float, int]] = {}
    for i in range(len(xy)):
        earlier = np.flatnonzero(travelled[i] - travelled >= min_separation_m)
        if earlier.size:
            gaps = np.linalg.norm(xy[earlier] - xy[i], axis=1)
            k = int(np.argmin(gaps))
            if gaps[k] < radius_m:
                best[i] = (float(gaps[k]), int(earlier[k]))
    return [
        _revisit(trajectory, aligned, i, *best[i][::-1])
        for run in _runs(sorted(best), travelled, radius_m)
        for i in _spaced(run, travelled, every_m)
    ]


def _runs(indices: list[int], travelled: np.ndarray, gap_m: float) -> list[list[int]]:
    runs: list[list[int]] = []
    for i in indices:
        if runs and travelled[i] - travelled[runs[-1][-1]] <= gap_m:
            runs[-1].append(i)
        else:
            runs.append([i])
    return runs


def _spaced(run: list[int], travelled: np.ndarray, every_m: float) -> list[int]:
    """The run's first scan, then one every ``every_m`` of travel, and its last scan."""
    chosen = [run[0]]
    for i in run[1:]:
        if travelled[i] - travelled[chosen[-1]] >= every_m:
            chosen.append(i)
    if run[-1] != chosen[-1] and travelled[run[-1]] - travelled[chosen[-1]] >= every_m / 5:
        chosen.append(run[-1])
    return chosen


def _revisit(trajectory: Trajectory, aligned: np.ndarray, i: int, j: int, gap_m: float) -> Revisit:
    error = _relative(trajectory.odom_poses, i, j) - _relative(trajectory.true_poses, i, j)
    return Revisit(
        earlier_scan=j,
        later_scan=i,
        earlier_t=float(trajectory.t[j]),
        later_t=float(trajectory.t[i]),
        travelled_m=float(trajectory.travelled_m[i] - trajectory.travelled_m[j]),
        true_gap_m=gap_m,
        relative_error_m=float(np.hypot(error[0], error[1])),
        relative_error_deg=abs(math.degrees(math.remainder(error[2], math.tau))),
        absolute_error_m=float(np.linalg.norm(aligned[i, :2] - trajectory.true_poses[i, :2])),
    )
