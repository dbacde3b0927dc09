"""The tour simulator: a recipe (world + route + narration + sensors + seed) -> a tour.

Messages, merged in time order (ties: odometry, true_pose, scan, utterance):

* ``odometry`` at ``odometry.rate_hz``: the dead-reckoned pose, odometry frame, from (0, 0, 0);
* ``scan`` at ``laser.rate_hz``, carrying ``odom``, the dead-reckoned pose at that instant;
* ``true_pose`` at every scan time, world frame;
* ``utterance`` when the route reaches the entry's ``at_waypoint`` (or at scan ``at_scan``);
  an entry with ``audio`` is spoken by espeak-ng into that clip, beside the sample tours
  (the recipe folder's parent), and the tour is version 2.

Laser convention: the field of view is split into ``beam_count`` equal sectors and beam k
points at the centre of sector k, so ``angle_increment = fov / beam_count`` and
``angle_min = -fov / 2 + angle_increment / 2`` (symmetric about the laser's x axis).

Randomness: ``numpy.random.default_rng(seed)`` spawns two independent streams, odometry
then laser, so a recipe and seed give the same messages bit for bit.
"""

from __future__ import annotations

import math
import os
from importlib import metadata
from pathlib import Path

import numpy as np

from core.errors import ConfigError
from core.tours.format import (
    AUDIO_VERSION,
    FORMAT_VERSION,
    LaserGeometry,
    Message,
    OdometryMessage,
    Pose2,
    Provenance,
    Region,
    ScanMessage,
    TourHeader,
    TruePoseMessage,
    UtteranceMessage,
)
from core.tours.recipes import (
    GridWorldSpec,
    LaserSpec,
    NarrationSpec,
    RouteSpec,
    SimulatedRecipe,
    WorldSpec,
    load_spec,
)
from core.tours.simulation.carmen_map import STATA_MAP_ATTRIBUTION
from core.tours.simulation.odometry_drift import drifting_odometry
from core.tours.simulation.ray_casting import simulate_scans
from core.tours.simulation.route import Trajectory, follow_route, interpolate_poses
from core.tours.simulation.world import world_from_spec

_ORDER = {"odometry": 0, "true_pose": 1, "scan": 2, "utterance": 3}


def laser_geometry(spec: LaserSpec) -> LaserGeometry:
    """Header laser geometry for a LaserSpec (centred-sector convention, see module doc)."""
    increment = math.radians(spec.fov_deg) / spec.beam_count
    return LaserGeometry(
        mount=Pose2(x=spec.mount_x_m, y=0.0, theta=0.0),
        angle_min=-math.radians(spec.fov_deg) / 2 + increment / 2,
        angle_increment=increment,
        beam_count=spec.beam_count,
        range_min=0.0,
        range_max=spec.range_max_m,
    )


def _generator_name() -> str:
    try:
        return f"semantic-maps {metadata.version('semantic-maps')}"
    except metadata.PackageNotFoundError:
        return "semantic-maps (version unknown)"


def _provenance(
    recipe: SimulatedRecipe, recipe_dir: Path, world_spec: GridWorldSpec | object
) -> Provenance:
    """Source files relative to the recipe, and who made the maps."""
    files = [recipe.world, recipe.route, recipe.narration]
    attribution = recipe.attribution
    if isinstance(world_spec, GridWorldSpec):
        world_dir = (recipe_dir / recipe.world).parent
        extra = [world_spec.map_file] + ([world_spec.tag_file] if world_spec.tag_file else [])
        files += [os.path.relpath(world_dir / name, recipe_dir) for name in extra]
        attribution = attribution or world_spec.source or STATA_MAP_ATTRIBUTION
    files = [Path(name).as_posix() for name in files]
    return Provenance(
        source="simulated",
        source_files=files,
        generator=_generator_name(),
        attribution=attribution,
        notes=f"mirrors {recipe.mirrors}; seed {recipe.seed}",
    )


def _utterances(
    narration: NarrationSpec, trajectory: Trajectory, scan_times_s: np.ndarray, where: str
) -> list[UtteranceMessage]:
    """Utterance messages at the waypoint (or scan) each entry names."""
    messages = []
    times: tuple[float, ...] | np.ndarray
    for number, entry in enumerate(narration.entries):
        if entry.at_waypoint is not None:
            times, index, what = trajectory.waypoint_times_s, entry.at_waypoint, "waypoint"
        elif entry.at_scan is not None:
            times, index, what = scan_times_s, entry.at_scan, "scan"
        else:
            raise ConfigError(f"{where}: entries.{number}: give at_waypoint or at_scan")
        if not 0 <= index < len(times):
            raise ConfigError(
                f"{where}: entries.{number}: {what} {index} does not exist "
                f"(the tour has {len(times)})"
            )
        messages.append(
            UtteranceMessage(
                t=float(times[index]),
                text=entry.text,
                source="speech" if entry.audio else entry.source,
                meaning=entry.meaning,
                audio=entry.audio,
            )
        )
    return messages


def _pose_messages(t_s: np.ndarray, poses: np.ndarray, kind: type) -> list[Message]:
    return [
        kind(t=float(t), x=float(x), y=float(y), theta=float(th))
        for t, (x, y, th) in zip(t_s, poses)
    ]


def _scan_messages(t_s: np.ndarray, ranges_m: np.ndarray, odom: np.ndarray) -> list[ScanMessage]:
    scans = []
    for t, ranges, (x, y, th) in zip(t_s, ranges_m, odom):
        values = [None if math.isnan(r) else r for r in ranges.tolist()]
        scans.append(
            ScanMessage(
                t=float(t), ranges=values, odom=Pose2(x=float(x), y=float(y), theta=float(th))
            )
        )
    return scans


def simulate(recipe: SimulatedRecipe, recipe_dir: Path) -> tuple[TourHeader, list[Message]]:
    """Simulate the tour a recipe describes; paths in it resolve against ``recipe_dir``."""
    recipe_dir = Path(recipe_dir)
    # 1. Read the world, route and narration; build the world grid.
    world_path = recipe_dir / recipe.world
    world_spec = load_spec(world_path, WorldSpec)
    route = load_spec(recipe_dir / recipe.route, RouteSpec)
    narration = load_spec(recipe_dir / recipe.narration, NarrationSpec)
    world = world_from_spec(world_spec, world_path.parent)
    spoken = _speak_clips(recipe, narration, recipe_dir.parent)
    # 2. Walk the route at the odometry rate; dead-reckon it with drift.
    trajectory = follow_route(
        route, world, recipe.odometry.rate_hz, where=str(recipe_dir / recipe.route)
    )
    odometry_rng, laser_rng = np.random.default_rng(recipe.seed).spawn(2)
    T_odom_base = drifting_odometry(trajectory.T_world_base, recipe.odometry, odometry_rng)
    # 3. Scan from the true poses at the laser rate.
    laser = laser_geometry(recipe.laser)
    scan_t = np.arange(0.0, trajectory.duration_s + 1e-9, 1.0 / recipe.laser.rate_hz)
    T_world_scan = trajectory.poses_at(scan_t)
    ranges = simulate_scans(world, T_world_scan, laser, recipe.laser.range_noise_std_m, laser_rng)
    odom_at_scan = interpolate_poses(scan_t, trajectory.t_s, T_odom_base)
    # 4. Merge every stream in time order.
    messages: list[Message] = _pose_messages(trajectory.t_s, T_odom_base, OdometryMessage)
    messages += _pose_messages(scan_t, T_world_scan, TruePoseMessage)
    messages += _scan_messages(scan_t, ranges, odom_at_scan)
    messages += _utterances(narration, trajectory, scan_t, str(recipe_dir / recipe.narration))
    messages.sort(key=lambda m: (m.t, _ORDER[m.type]))
    header = _header(recipe, recipe_dir, world_spec, laser, world.regions, spoken)
    return header, messages


def _speak_clips(recipe: SimulatedRecipe, narration: NarrationSpec, tours_dir: Path) -> bool:
    """Speak the entries that name a clip; whether there were any."""
    entries = [entry for entry in narration.entries if entry.audio is not None]
    if not entries:
        return False
    if recipe.speech is None:
        raise ConfigError(f"{recipe.name}: narration names audio clips: give the recipe speech")
    from core.speech.tour_clips import make_clips

    texts, names = [e.text for e in entries], [e.audio or "" for e in entries]
    make_clips(texts, tours_dir, names, recipe.speech.voice, recipe.speech.words_per_minute)
    return True


def _header(
    recipe: SimulatedRecipe,
    recipe_dir: Path,
    world_spec: object,
    laser: LaserGeometry,
    regions: tuple[Region, ...],
    spoken: bool = False,
) -> TourHeader:
    return TourHeader(
        version=AUDIO_VERSION if spoken else FORMAT_VERSION,
        name=recipe.name,
        description=recipe.description,
        laser=laser,
        provenance=_provenance(recipe, recipe_dir, world_spec),
        license=recipe.license,
        node_spacing_m=recipe.node_spacing_m,
        regions=list(regions),
    )


def simulate_recipe_file(recipe_path: str | Path) -> tuple[TourHeader, list[Message]]:
    """Read a simulated recipe file and simulate it."""
    recipe = load_spec(recipe_path, SimulatedRecipe)
    return simulate(recipe, Path(recipe_path).parent)
