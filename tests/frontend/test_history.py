"""The guide's utterance history, folded from typed session events."""

from app.session.protocol import NodeAddedEvent
from frontend.history import HistoryRow, UtteranceHistory
from frontend.panels import history_html
from tests.frontend.conftest import TEXT, said, state


def test_an_outcome_replaces_the_pending_row_and_keeps_where_it_was_heard():
    history = UtteranceHistory()
    history.add([said(1, "received", None)])
    history.add([said(1, "received", None), said(2, "queued", 7)])  # resent: seq 1 once
    history.add([said(5, "grounded", 12, detail="in 3 of 3")])
    assert history.rows == [HistoryRow(TEXT, "grounded", 7, "in 3 of 3")]


def test_the_same_words_said_again_get_a_new_row():
    history = UtteranceHistory()
    history.add([said(1, "received", None), said(2, "labelled", 4), said(3, "received", None)])
    assert [(row.status, row.node) for row in history.rows] == [("labelled", 4), ("received", None)]
    history.add([said(4, "not_understood", 9)])
    assert [(row.status, row.node) for row in history.rows] == [
        ("labelled", 4),
        ("not_understood", 9),
    ]


def test_only_utterances_make_rows_and_a_reset_clears_them():
    history = UtteranceHistory()
    added = NodeAddedEvent(
        session="tour",
        seq=2,
        node=7,
        t=1.0,
        T_odom_node=(0.0, 0.0, 0.0),
        points=10,
        latency_ms=1.0,
        loop_closures=0,
        resampled=False,
    )
    history.add([said(1, "received", None), added, state(3, reset=False)])
    assert len(history.rows) == 1
    history.add([state(4, reset=True)])
    assert history.rows == [] and history.seen == set()
    history.add([said(1, "labelled", 2)])  # from before the reset, late: stale
    assert history.rows == []
    history.add([said(5, "labelled", 2)])  # the re-run's words (the hub counts on)
    assert history.rows == [HistoryRow(TEXT, "labelled", 2)]


def test_an_undo_replaces_the_outcome_row():
    history = UtteranceHistory()
    history.add([said(1, "received", None), said(2, "labelled", 4)])
    history.add([said(3, "undone", 4, detail="taken back")])
    assert history.rows == [HistoryRow(TEXT, "undone", 4, "taken back")]


def test_history_html_lists_the_newest_first_with_status_and_detail():
    rows = [HistoryRow("this is the gym", "labelled", 3), HistoryRow("a <b>", "queued", 5, "x")]
    shown = history_html(rows)
    assert shown.index("a &lt;b&gt;") < shown.index("this is the gym")
    assert "waiting to ground" in shown and "<b>node 3</b>" in shown
    assert "Nothing said yet" in history_html([])


def test_a_browsers_own_rows_show_until_the_session_reports_them():
    from frontend.history import REFUSED_KEPT, Echo, HistoryRow, UtteranceHistory

    history, echo = UtteranceHistory(), Echo()
    echo.sent("this is the gym", history)
    echo.refuse("x" * 80, "too long: 600 characters, at most 500")
    echo.sent("the lab is down the hall", history)
    assert [(r.text[:4], r.status) for r in echo.rows(history)] == [
        ("this", "received"),
        ("xxxx", "refused"),
        ("the ", "received"),
    ]
    history.add([said(1, "received", None, text="this is the gym")])
    history.add([said(2, "labelled", 4, text="this is the gym")])
    rows = echo.rows(history)
    assert rows[0] == HistoryRow("this is the gym", "labelled", 4)
    assert [r.status for r in rows] == ["labelled", "refused", "received"]
    history.add([state(3, reset=True)])  # a seek: the session's rows go, the count stays
    assert [r.status for r in echo.rows(history)] == ["refused", "received"]
    for k in range(REFUSED_KEPT + 2):
        echo.refuse(f"no {k}", "no")
    assert sum(r.status == "refused" for r in echo.rows(history)) == REFUSED_KEPT
