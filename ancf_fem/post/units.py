"""The names of the units of the declared unit systems (a scene's ``units``, docs/scene.md); with none declared
no unit is claimed. The dimensions are those of the model's input: length, force, force x length, stress, energy."""
from __future__ import annotations

#: unit names of the declared unit systems, by dimension
UNIT_NAMES = {"SI": {"length": "m", "force": "N", "force*length": "N m", "stress": "Pa", "energy": "J",
                     "1/length": "1/m", "rad/length": "rad/m", "1": ""},
              "mm-N-t-s": {"length": "mm", "force": "N", "force*length": "N mm", "stress": "MPa",
                           "energy": "mJ", "1/length": "1/mm", "rad/length": "rad/mm", "1": ""}}


def unit(dimension: str, system: str | None) -> str:
    """The name of a dimension ('length', 'stress', ...) in a declared unit system; '' where none is declared."""
    return UNIT_NAMES.get(system or "", {}).get(dimension, "")


def unit_names(system: str | None, units: dict[str, str]) -> dict[str, str]:
    """A dict of dimensions (key -> 'force', ...) with the names of a declared unit system ('SI', 'mm-N-t-s');
    unchanged for None."""
    names = UNIT_NAMES.get(system or "", {})
    return {k: names.get(v, v) for k, v in units.items()}
