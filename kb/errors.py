"""Errors that reach the user as one ``error:`` line (exit code 2)."""

from __future__ import annotations


class InputError(ValueError):
    """Bad user input: a scenario file, a rule file, a command-line value.

    ``source`` names the file (or option), ``where`` the field or line. The CLI
    prints ``error: <source>: <where>: <message>`` and exits with code 2.
    """

    def __init__(self, source: str, where: str, message: str) -> None:
        self.source = str(source)
        self.where = str(where)
        self.message = message
        super().__init__(self.line())

    def line(self) -> str:
        """One line, whatever the parts hold (a TOML key may contain a newline)."""
        parts = [p for p in (self.source, self.where) if p]
        return " ".join(": ".join(parts + [self.message]).splitlines())


class SolveTimeout(RuntimeError):
    """clingo did not finish within the knowledge base's time limit."""


_ESCAPES = {'"': '\\"', "\\": "\\\\", "\n": "\\n", "\t": "\\t", "\r": "\\r", "\b": "\\b", "\f": "\\f"}


def toml_value(value: object, limit: int = 60) -> str:
    """A value as TOML spells it (``true``, ``"text"``, ``[0, 1]``, ``inf``), cut to about ``limit``
    characters: how error messages show what the user wrote (every package's, from this one place)."""
    text = _spell(value)
    return text if len(text) <= limit else text[:limit] + "..."


def _spell(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value) if value.bit_length() < 4000 else f"<an integer of {value.bit_length()} bits>"
    if isinstance(value, float):
        return repr(value)  # inf, -inf and nan as TOML spells them
    if isinstance(value, str):
        return '"' + "".join(_ESCAPES.get(c, c if c.isprintable() else f"\\u{ord(c):04x}") for c in value[:200]) + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_spell(v) for v in list(value)[:20]) + (", ...]" if len(value) > 20 else "]")
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k} = {_spell(v)}" for k, v in list(value.items())[:20]) + "}"
    if value is None:
        return "(nothing)"
    return str(value)
