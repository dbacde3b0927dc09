from pathlib import Path

import pytest

from core.errors import TourFormatError
from core.tours.format import OdometryMessage
from core.tours.log_readers.carmen import CarmenLog
from core.tours.log_readers.records import LogRecord
from core.tours.log_readers.relations import (
    merge_relations,
    read_relations,
    relation_times,
    to_tour_time,
)

DATA = Path(__file__).resolve().parents[2] / "data"
ACES, RELATIONS = DATA / "aces_head.clf", DATA / "aces_head.relations"


def _messages():
    relations = read_relations(RELATIONS)
    ipc_to_tour, tour_times = CarmenLog(ACES).scan_times(relation_times(relations))
    return to_tour_time(relations, ipc_to_tour, tour_times)


def test_relations_file_is_read_in_full():
    relations = read_relations(RELATIONS)
    assert len(relations) == 14
    first = relations[0]
    assert (first.t1, first.t2, first.dx, first.dy, first.dtheta) == pytest.approx(
        (90.239599, 90.719599, 0.42233, -0.00075, 0.01726)
    )


def test_relations_map_ipc_times_to_logger_times():
    messages, unmatched = _messages()
    assert (len(messages), unmatched) == (8, 6)
    first = messages[0]
    # FLASER with ipc 90.239599 has logger 20.059900; ipc 90.719599 has logger 20.539900
    assert (first.t1, first.t2, first.t) == pytest.approx((20.0599, 20.5399, 20.5399))
    last = messages[-1]
    assert (last.t1, last.t2) == pytest.approx((26.770500, 27.369900))
    assert [m.t for m in messages] == sorted(m.t for m in messages)


def test_merged_relation_follows_both_of_its_scans():
    messages, _ = _messages()
    merged = [r.message for r in merge_relations(CarmenLog(ACES).records(), messages)]
    times = [m.t for m in merged]
    assert all(a <= b for a, b in zip(times, times[1:]))
    for position, message in enumerate(merged):
        if message.type == "true_relation":
            before = {m.t for m in merged[:position] if m.type == "scan"}
            assert message.t1 in before and message.t2 in before


def test_relations_left_over_come_at_the_end():
    messages, _ = _messages()
    records = [LogRecord(OdometryMessage(t=1.0, x=0, y=0, theta=0))]
    merged = [r.message.type for r in merge_relations(records, messages)]
    assert merged == ["odometry"] + ["true_relation"] * 8


def test_malformed_relation_line_names_file_and_line(tmp_path):
    path = tmp_path / "bad.relations"
    path.write_text(RELATIONS.read_text().splitlines()[0] + "\n1.0 2.0 0.1\n")
    with pytest.raises(TourFormatError) as caught:
        read_relations(path)
    assert str(caught.value) == (
        f"{path}:2: relation: 3 tokens, expected 8 (t1 t2 dx dy dz droll dpitch dyaw)"
    )
