"""A typed, ranged, described parameter, and shorthands to declare one."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

DOUBLE = "double"
INTEGER = "integer"
BOOL = "bool"
STRING = "string"
DOUBLE_ARRAY = "double_array"
INTEGER_ARRAY = "integer_array"
STRING_ARRAY = "string_array"


@dataclass(frozen=True)
class ParamSpec:
    """One typed, ranged, described parameter."""

    type: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    low_open: bool = False  # True: value must be > low (else >= low)
    choices: tuple[str, ...] = ()
    length: int | None = None  # fixed array length, if any
    length_of: str | None = None  # array must be as long as this other (shared) array

    def allowed(self) -> str:
        """Human-readable statement of what values are allowed."""
        kind = {
            DOUBLE: "a floating-point number",
            INTEGER: "an integer",
            BOOL: "true or false",
            STRING: "a string",
            DOUBLE_ARRAY: "a list of floating-point numbers",
            INTEGER_ARRAY: "a list of integers",
            STRING_ARRAY: "a list of strings",
        }[self.type]
        parts = [kind]
        if self.choices:
            parts.append("one of " + ", ".join(repr(c) for c in self.choices))
        if self.low is not None or self.high is not None:
            lo = "-inf" if self.low is None else f"{self.low:g}"
            hi = "inf" if self.high is None else f"{self.high:g}"
            scalar = self.type in (DOUBLE, INTEGER)
            bracket = "(" if self.low_open else "["
            parts.append(f"{'' if scalar else 'each '}in {bracket}{lo}, {hi}]")
        if self.length is not None:
            parts.append(f"of length {self.length}")
        if self.length_of is not None:
            parts.append(f"as long as {self.length_of}")
        return ", ".join(parts)


def _d(
    default: float,
    desc: str,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
) -> ParamSpec:
    return ParamSpec(DOUBLE, default, desc, low, high, low_open)


def _da(
    default: list[float],
    desc: str,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    length: int | None = None,
    length_of: str | None = None,
) -> ParamSpec:
    return ParamSpec(
        DOUBLE_ARRAY, default, desc, low, high, low_open, length=length, length_of=length_of
    )


def _i(default: int, desc: str, low: int | None = None, high: int | None = None) -> ParamSpec:
    return ParamSpec(INTEGER, default, desc, low, high)


def _b(default: bool, desc: str) -> ParamSpec:
    return ParamSpec(BOOL, default, desc)


def _s(default: str, desc: str, choices: tuple[str, ...] = ()) -> ParamSpec:
    return ParamSpec(STRING, default, desc, choices=choices)
