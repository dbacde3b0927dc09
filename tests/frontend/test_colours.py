from frontend.colours import LABEL_PALETTE, UNLABELLED, LabelColours, edge_colour, hex_colour


def test_label_colours_are_stable_and_first_seen():
    colours = LabelColours()
    colours.add(["lobby", "gym"])
    first = {label: colours.colour(label) for label in ("lobby", "gym")}
    colours.add(["atrium", "gym"])  # a new label sorting first changes nobody's colour
    assert {label: colours.colour(label) for label in ("lobby", "gym")} == first
    assert colours.colour("lobby") == LABEL_PALETTE[0]
    assert colours.colour("atrium") == LABEL_PALETTE[2]
    assert len({c for _, c in colours.items()}) == 3
    assert colours.colour(None) == UNLABELLED


def test_edge_kinds_have_distinct_colours():
    kinds = ("temporal", "metric", "semantic")
    assert len({edge_colour(kind) for kind in kinds}) == 3
    assert hex_colour((255, 0, 16)) == "#ff0010"
