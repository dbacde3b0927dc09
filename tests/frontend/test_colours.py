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


def test_no_label_colour_is_confusable_with_another_or_with_a_mark():
    from frontend.colours import MIN_DELTA_E, RESERVED, delta_e

    for k, colour in enumerate(LABEL_PALETTE):
        for other in LABEL_PALETTE[k + 1 :]:
            assert delta_e(colour, other) >= MIN_DELTA_E, (colour, other)
        for mark, reserved in RESERVED.items():
            assert delta_e(colour, reserved) >= MIN_DELTA_E, (colour, mark)
    assert delta_e(RESERVED["robot"], RESERVED["true path"]) >= MIN_DELTA_E
    assert delta_e((255, 0, 0), (255, 0, 0)) == 0.0
    assert abs(delta_e((0, 0, 0), (255, 255, 255)) - 100.0) < 0.1  # black to white: L* 0..100


def test_the_legend_lists_only_the_labels_asked_for():
    colours = LabelColours()
    colours.add(["lobby", "gym", "lab"])
    assert [label for label, _ in colours.items(["lab", "lobby"])] == ["lobby", "lab"]
    assert colours.items([]) == []
