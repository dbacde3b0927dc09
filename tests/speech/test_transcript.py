"""The engine's choice among the n-best: the most confident alternative it understands."""

from __future__ import annotations

from core.speech.transcript import Alternative, Transcript, best_understood


def test_the_most_confident_understood_alternative_is_chosen() -> None:
    alternatives = (
        Alternative("is this the copy room", 0.6),
        Alternative("this is the copy room", 0.25),
        Alternative("this is the coffee room", 0.15),
    )
    choice = best_understood(alternatives)
    assert choice is not None and choice.index == 1
    assert choice.result.understood
    assert choice.result.clauses[0].figure == "copy room"


def test_when_nothing_is_understood_the_first_is_kept_with_its_reason() -> None:
    alternatives = (Alternative("purple monkey", 0.7), Alternative("turn left", 0.3))
    choice = best_understood(alternatives)
    assert choice is not None and choice.index == 0
    assert not choice.result.understood and "not a place description" in str(choice.result.reason)


def test_equal_confidence_keeps_the_decoders_order() -> None:
    alternatives = (
        Alternative("the gym is down the hall", 0.5),
        Alternative("the gym is past the hall", 0.5),
    )
    choice = best_understood(alternatives)
    assert choice is not None and choice.index == 0


def test_empty_transcript() -> None:
    assert best_understood(()) is None
    assert Transcript((), 0.0).best is None


def test_json_payloads() -> None:
    transcript = Transcript((Alternative("this is the lab", 0.91234, "general"),), 1.23456)
    assert transcript.to_json() == {
        "alternatives": [{"text": "this is the lab", "confidence": 0.9123, "model": "general"}],
        "duration_s": 1.235,
    }
    choice = best_understood(transcript.alternatives)
    assert choice is not None
    payload = choice.to_json()
    assert payload["index"] == 0 and payload["parse"]["clauses"][0]["figure"] == "lab"
