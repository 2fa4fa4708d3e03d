"""Turn parameter values from the command line or a TOML table into typed values.

Overrides such as ``--trainer-param consistency=0.7`` arrive as strings, the same
parameter in a scenario's ``[trainer]`` table arrives typed (``0.7``, ``true``,
``[0, 1]``). Both go through these functions, which raise ``ValueError`` with a
message fit for one ``error:`` line; the ``make_*`` factories turn it into an
``InputError`` that names the option and the parameter.
"""

from __future__ import annotations

import math

from kb.errors import toml_value


class ParamError(ValueError):
    """A parameter value out of its range; ``field`` names the parameter."""

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")


_TRUE = ("true", "yes", "on", "1")
_FALSE = ("false", "no", "off", "0")


def to_float(value: object) -> float:
    """A finite float from a number or a numeric string (booleans are refused)."""
    if isinstance(value, bool):
        raise ValueError(f"expected a number, got {toml_value(value)}")
    if isinstance(value, (int, float)):
        try:
            number = float(value)
        except OverflowError:  # an integer beyond any float (TOML takes 400 digits)
            raise ValueError("expected a finite number, got an integer too large for a float") from None
    elif isinstance(value, str):
        try:
            number = float(value.strip())
        except ValueError:
            raise ValueError(f"expected a number, got {toml_value(value)}") from None
    else:
        raise ValueError(f"expected a number, got {toml_value(value)}")
    if not math.isfinite(number):
        raise ValueError(f"expected a finite number, got {toml_value(value)}")
    return number


def to_int(value: object) -> int:
    """An int from an int, an integral float or an integer string."""
    if isinstance(value, bool):
        raise ValueError(f"expected an integer, got {toml_value(value)}")
    if isinstance(value, int):
        return value
    if isinstance(value, float):
        if value.is_integer():
            return int(value)
        raise ValueError(f"expected an integer, got {toml_value(value)}")
    if isinstance(value, str):
        try:
            return int(value.strip())
        except ValueError:  # also an integer of more than 4300 digits (Python's int-from-text limit)
            raise ValueError(f"expected an integer, got {toml_value(value)}") from None
    raise ValueError(f"expected an integer, got {toml_value(value)}")


def to_bool(value: object) -> bool:
    """A bool from a bool or one of true/false, yes/no, on/off, 1/0."""
    if isinstance(value, bool):
        return value
    if isinstance(value, int) and value in (0, 1):
        return bool(value)
    if isinstance(value, str):
        text = value.strip().lower()
        if text in _TRUE:
            return True
        if text in _FALSE:
            return False
    raise ValueError(f"expected true or false, got {toml_value(value)}")


def to_probability(value: object) -> float:
    """A float in [0, 1]; ``true``/``false`` read as 1.0/0.0 (e.g. ``myopia=true``)."""
    if isinstance(value, bool) or (isinstance(value, str) and value.strip().lower() in ("true", "false")):
        return 1.0 if to_bool(value) else 0.0
    return to_float(value)


def to_index_set(value: object) -> tuple[int, ...] | str:
    """Rule indices: ``"all"``, ``"none"``, an int, ``"[0,1]"``, ``"0,1"`` or a list of ints.

    Returns the string ``"all"`` or a sorted tuple of distinct non-negative ints. A list with one
    bracket (``"[0,1"``) or brackets inside is malformed.
    """
    if isinstance(value, str):
        text = value.strip().lower()
        if text == "all":
            return "all"
        if text in ("none", "", "[]"):
            return ()
        if text.startswith("[") != text.endswith("]") or "[" in text[1:-1] or "]" in text[1:-1]:
            raise ValueError(f"malformed list of rule indices {toml_value(value)}: write [0, 1], 0,1, all or none")
        text = text.removeprefix("[").removesuffix("]")
        items: list[object] = [part for part in (p.strip() for p in text.split(",")) if part]
    elif isinstance(value, (list, tuple)):
        items = list(value)
    elif isinstance(value, int) and not isinstance(value, bool):
        items = [value]
    else:
        raise ValueError(f"expected \"all\", \"none\" or a list of rule indices, got {toml_value(value)}")
    indices: set[int] = set()
    for item in items:
        try:
            index = to_int(item)
        except ValueError:
            raise ValueError(f"expected rule indices (integers), got {toml_value(item)}") from None
        if index < 0:
            raise ValueError(f"rule indices are >= 0, got {index}")
        indices.add(index)
    return tuple(sorted(indices))
