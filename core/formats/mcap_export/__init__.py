"""Tours and mapped results as MCAP in Foxglove's well-known schemas, and back
(``writer``; the Foxglove messages in ``tour_channels`` and ``map_channels``)."""

from core.formats.mcap_export.map_channels import MapLayers
from core.formats.mcap_export.writer import (
    export_tour_mcap,
    is_tour_mcap,
    read_tour_mcap,
    tour_from_mcap,
)

__all__ = ["MapLayers", "export_tour_mcap", "is_tour_mcap", "read_tour_mcap", "tour_from_mcap"]
