"""``/api/sessions/{id}/snapshot``, ``/route`` and ``/export/*``: the map, read by anyone.

The snapshot, route and regions come from the latest published snapshot; result.json, the
ROS map pair and the g2o graph are computed on the session's worker from its engines.
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query
from fastapi.responses import PlainTextResponse, Response

from app.server import exports, worker
from app.server.auth import ReviewerOrGuide, SessionDep, SettingsDep
from app.server.errors import responses
from app.server.worker import Mode
from app.session.session import Session
from app.settings import Settings
from core.formats import ros_map
from core.mapping.occupancy import OccupancyGrid

READ_MAP = responses(401, 404, 409, 422, 503)


def body_of(media_type: str, text: bool = True) -> dict[int | str, dict]:
    """OpenAPI's 200 of an export that is not JSON (its refusals still are)."""
    return {200: {"content": {media_type: {"schema": {"type": "string"}} if text else {}}}}


router = APIRouter(
    prefix="/api/sessions/{session_id}", dependencies=[ReviewerOrGuide], responses=READ_MAP
)
Resolution = Annotated[float, Query(ge=0.02, le=1.0)]


@router.get("/snapshot", tags=["maps"])
async def snapshot(session: SessionDep, mode: Mode = "semantic") -> dict:
    """The latest published snapshot of the particle set (``core.mapping.snapshot``)."""
    return worker.published(session, mode).to_dict()


@router.get("/route", tags=["maps"])
async def route(session: SessionDep, to: str) -> dict:
    """From the robot to ``to``: the top particle's shortest path to that label's node."""
    return exports.route(worker.published(session, "semantic"), to)


@router.get("/export/result.json", tags=["exports"])
async def result(session: SessionDep, settings: SettingsDep, mode: Mode = "semantic") -> dict:
    """The ``replay --out`` JSON: tour, mode, config, snapshot, timing, metrics."""
    return await worker.query(
        session,
        mode,
        lambda e, d: exports.result_dict(d.source.name, e, d.source.header, d.truth),
        settings,
    )


async def _top_grid(
    session: Session, settings: Settings, mode: Mode, resolution_m: float
) -> OccupancyGrid:
    """The top particle's occupancy grid, built on the session's worker."""
    return await worker.query(
        session, mode, lambda e, d: exports.top_grid(e, resolution_m), settings
    )


@router.get("/export/map.pgm", tags=["exports"], responses=body_of("image/x-portable-graymap"))
async def map_pgm(
    session: SessionDep,
    settings: SettingsDep,
    mode: Mode = "semantic",
    resolution_m: Resolution = 0.1,
) -> Response:
    grid = await _top_grid(session, settings, mode, resolution_m)
    return Response(ros_map.pgm_bytes(grid), media_type="image/x-portable-graymap")


@router.get("/export/map.yaml", tags=["exports"], responses=body_of("application/yaml", text=False))
async def map_yaml(
    session: SessionDep,
    settings: SettingsDep,
    mode: Mode = "semantic",
    resolution_m: Resolution = 0.1,
) -> PlainTextResponse:
    grid = await _top_grid(session, settings, mode, resolution_m)
    return PlainTextResponse(ros_map.map_yaml(grid), media_type="application/yaml")


@router.get("/export/graph.g2o", tags=["exports"], responses=body_of("text/plain"))
async def graph(
    session: SessionDep, settings: SettingsDep, mode: Mode = "semantic"
) -> PlainTextResponse:
    text = await worker.query(session, mode, lambda e, d: exports.g2o_text(e), settings)
    return PlainTextResponse(text)


@router.get("/export/regions.json", tags=["exports"])
async def regions(session: SessionDep, mode: Mode = "semantic") -> dict:
    return exports.regions(worker.published(session, mode))
