"""One ``APIRouter`` per resource: sessions, replay control, maps and exports, sockets."""
