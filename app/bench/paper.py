"""The paper's reference numbers, quoted in the bench report beside the sample tours.

Each table maps a sample tour to the paper's dataset it mirrors (Hemachandra et al.,
Tables 2-4 and sections 5.1.2 and 5.2), and the real logs' numbers of Kümmerle et al. 2009.
"""

from __future__ import annotations

# Sample tour -> (paper dataset, mean delay s, std s); Table 2.
PAPER_DELAY_S = {
    "offices": ("MIT 32-36-38", 0.532, 3.138),
    "corridors": ("Killian Court", 0.682, 2.726),
    "killian_court": ("Killian Court", 0.682, 2.726),
    "campus_large": ("Indoor/Outdoor Large", 2.186, 4.670),
}
# Sample tour -> region type -> (baseline %, SG %); Table 3 (None: not reported).
PAPER_ACCURACY = {
    "campus_large": {
        "cafeteria": (20, 36),
        "entrance": (43, 46),
        "elevator_lobby": (46, 46),
        "hallway": (8, 8),
        "lobby": (8, 13),
        "amphitheater": (25, 53),
        "courtyard": (12, 47),
        "gym": (33, 48),
    },
    "corridors": {
        "cafeteria": (23, 45),
        "entrance": (12, 47),
        "elevator_lobby": (49, 49),
        "hallway": (18, 19),
        "lobby": (34, 47),
        "lab": (0, 47),
    },
    "offices": {
        "elevator_lobby": (None, 34),
        "hallway": (None, 36),
        "lobby": (None, 29),
        "lab": (None, 42),
        "office": (None, 53),
        "conference_room": (None, 51),
    },
    "stata_floor8": {
        "elevator_lobby": (None, 40),
        "hallway": (None, 30),
        "lobby": (None, 21),
        "lab": (None, 37),
        "office": (None, 56),
        "conference_room": (None, 56),
    },
}
# Sample tour -> (paper experiment, baseline m, SG m); Table 4.
PAPER_PATH_M = {
    "stata_floor1": ("Small Indoor/Outdoor", 41.59, 23.50),
    "stata_floor1_allocentric": ("Small Indoor/Outdoor", 41.59, 23.50),
    "campus_large": ("Large Indoor/Outdoor", 68.14, 35.52),
    "corridors": ("Killian Court", 63.08, 40.76),
    "killian_court": ("Killian Court", 63.08, 40.76),
}
PAPER_TOPOLOGY_MASS = {"stata_floor1": 0.927, "campus_large": 0.935}  # sections 5.1.2, 5.2
# The sample tours that are real robot logs (the report's "Real logs" section).
REAL_LOGS = ("aces", "killian_court", "intel", "mit_csail")
# Kümmerle et al. 2009, mean translational relation error (m) per real log, by method:
# scan matching, RBPF (GMapping), graph mapping. Sample tour -> method -> metres.
KUMMERLE_METHODS = ("scan matching", "RBPF", "graph mapping")
KUMMERLE_M = {
    "intel": dict(zip(KUMMERLE_METHODS, (0.220, 0.070, 0.031))),
    "aces": dict(zip(KUMMERLE_METHODS, (0.173, 0.060, 0.044))),
    "mit_csail": dict(zip(KUMMERLE_METHODS, (0.106, 0.049, 0.004))),
    "killian_court": dict(zip(KUMMERLE_METHODS, (1.651, 0.122, 0.050))),
}
KUMMERLE_ACES_M = {method: KUMMERLE_M["aces"][method] for method in reversed(KUMMERLE_METHODS)}
