"""The sample tours shipped in ``sample_tours/``: finding them and regenerating them.

A sample tour ``NAME`` is the file ``sample_tours/NAME.jsonl.gz``, made from the recipe
``sample_tours/recipes/NAME.json`` by ``semantic-maps make-tours``. The folder is found
from ``$SEMANTIC_MAPS_TOURS``, else next to this package (a source checkout).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from core.errors import UnknownTourError
from core.recipes import ConvertedRecipe, Recipe, SimulatedRecipe, load_spec

DEFAULT_TOUR = "stata_floor1"
TOUR_SUFFIX = ".jsonl.gz"


def sample_tours_dir() -> Path:
    """The folder holding the sample tours and their recipes."""
    configured = os.environ.get("SEMANTIC_MAPS_TOURS")
    if configured:
        return Path(configured)
    return Path(__file__).resolve().parent.parent / "sample_tours"


def recipe_paths() -> dict[str, Path]:
    """Sample tour name -> its recipe file, sorted by name."""
    recipes = sample_tours_dir() / "recipes"
    return {path.stem: path for path in sorted(recipes.glob("*.json"))}


def list_sample_tours() -> list[str]:
    """Names of the sample tours that have been generated."""
    folder = sample_tours_dir()
    return sorted(path.name[: -len(TOUR_SUFFIX)] for path in folder.glob(f"*{TOUR_SUFFIX}"))


def resolve_tour(name_or_path: str | Path) -> Path:
    """A tour file from a path or a sample tour name; UnknownTourError if neither."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    candidate = sample_tours_dir() / f"{name_or_path}{TOUR_SUFFIX}"
    if candidate.is_file():
        return candidate
    known = ", ".join(list_sample_tours()) or "none generated yet (run make-tours)"
    raise UnknownTourError(f"no tour file or sample tour named {str(name_or_path)!r} "
                           f"(sample tours: {known})")


def load_recipe(name: str) -> tuple[Recipe, Path]:
    """The recipe of a sample tour and the file it came from."""
    paths = recipe_paths()
    if name not in paths:
        raise UnknownTourError(f"no recipe for {name!r} (recipes: {', '.join(paths)})")
    return load_spec(paths[name], Recipe), paths[name]


@dataclass(frozen=True)
class MadeTour:
    """What make-tours produced for one tour."""

    name: str
    path: Path
    kind: str
    details: str


def make_tour(name: str, out_dir: Path | None = None) -> MadeTour:
    """Regenerate one sample tour from its recipe (simulate or convert)."""
    recipe, recipe_file = load_recipe(name)
    out = (out_dir or sample_tours_dir()) / f"{name}{TOUR_SUFFIX}"
    maker: dict[type, Callable[..., str]] = {
        SimulatedRecipe: _make_simulated, ConvertedRecipe: _make_converted}
    details = maker[type(recipe)](recipe, recipe_file.parent, out)
    return MadeTour(name=name, path=out, kind=recipe.kind, details=details)


def _make_simulated(recipe: SimulatedRecipe, recipe_dir: Path, out: Path) -> str:
    from core.simulation import simulate
    from core.tour_io import write_tour

    header, messages = simulate(recipe, recipe_dir)
    write_tour(out, header, messages)
    return f"simulated with seed {recipe.seed}"


def _make_converted(recipe: ConvertedRecipe, recipe_dir: Path, out: Path) -> str:
    from core.log_readers import convert_recipe

    report = convert_recipe(recipe, recipe_dir, out)
    return str(report)
