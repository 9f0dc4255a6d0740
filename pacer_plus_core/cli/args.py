"""Argument types of the command line: numbers checked where they are parsed.

A number outside its flag's range, or one that is not finite, is rejected by ``argparse`` itself with
one line naming the flag (``pacer-plus sumo: error: argument --duration: must be a number in (0,
3600], got 'nan'``), before any work starts. Each type keeps its range (``lo``, ``hi``, ``lo_open``,
``integer``) so that tests and the CLI fuzz channel (``reliability.channels``) can read it.
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable


class Number:
    """An ``argparse`` type: a finite float (or an int with ``integer``) within ``[lo, hi]``.

    ``lo_open`` makes the lower bound exclusive (``(0, 3600]``); ``None`` bounds are open-ended.
    """

    def __init__(self, lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
                 integer: bool = False) -> None:  # fmt: skip
        self.lo, self.hi, self.lo_open, self.integer = lo, hi, lo_open, integer
        self.__name__ = "int" if integer else "float"  # argparse names the type in its messages

    def describe(self) -> str:
        """The range in words: ``an integer >= 1``, ``a number in (0, 3600]``."""
        what = "an integer" if self.integer else "a number"
        if self.lo is not None and self.hi is not None:
            return f"{what} in {'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}]"
        if self.lo is not None:
            return f"{what} {'>' if self.lo_open else '>='} {self.lo:g}"
        if self.hi is not None:
            return f"{what} <= {self.hi:g}"
        return f"a finite {'integer' if self.integer else 'number'}"

    def accepts(self, value: float) -> bool:
        """Whether ``value`` (already a number) is finite and in range."""
        if not math.isfinite(value) or (self.integer and value != int(value)):
            return False
        if self.lo is not None and (value <= self.lo if self.lo_open else value < self.lo):
            return False
        return self.hi is None or value <= self.hi

    def __call__(self, text: str) -> float | int:
        """Parse ``text`` (``ArgumentTypeError`` naming the range when it is out of it)."""
        try:
            value = int(text) if self.integer else float(text)
        except (TypeError, ValueError):
            value = None
        if value is None or not self.accepts(value):
            raise argparse.ArgumentTypeError(f"must be {self.describe()}, got {text!r}")
        return value


def number(lo: float | None = None, hi: float | None = None, *, lo_open: bool = False) -> Number:
    """A float flag's type (see ``Number``)."""
    return Number(lo, hi, lo_open=lo_open)


def integer(lo: int | None = None, hi: int | None = None) -> Number:
    """An int flag's type (see ``Number``)."""
    return Number(lo, hi, integer=True)


ASSIST = number(0.0, 1.0)
"""``--assist``: the virtual assistant's scale, 0 (unassisted physics) to 1."""
BOOST_HELP = ("the assist's scale for a body about to fall (pelvis tipped or sunk: env.assist_boost, "
              "control.boosted_scale; 0: no boost; default: the policy file's)")
"""``--assist-boost``'s help, the same wherever the flag is."""
SEED = integer(0, 2**32 - 1)
"""``--seed``: numpy's and SUMO's seeds are unsigned 32-bit."""


def counts(lo: int = 1) -> Callable[[str], list[int]]:
    """A comma-separated list of integers ``>= lo`` (``bench runtime --pedestrians 1,20``)."""
    one = integer(lo)

    def parse(text: str) -> list[int]:
        parts = [t.strip() for t in str(text).split(",") if t.strip()]
        if not parts:
            raise argparse.ArgumentTypeError(f"must list integers >= {lo} separated by commas, got {text!r}")
        try:
            return [one(t) for t in parts]
        except argparse.ArgumentTypeError:
            raise argparse.ArgumentTypeError(f"must list integers >= {lo} separated by commas, got {text!r}") from None

    parse.__name__ = "counts"
    return parse
