"""Argument types of the package's command lines: a bad number is argparse's usage error naming the flag
(exit status 2), not a traceback from deeper down."""

from __future__ import annotations

import argparse
import math
from typing import Callable


def integer_at_least(lo: int) -> Callable[[str], int]:
    """An integer >= `lo`."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if value < lo:
            raise argparse.ArgumentTypeError(f"must be an integer >= {lo}, got {value}")
        return value

    return parse


def number_in(lo: float, hi: float) -> Callable[[str], float]:
    """A finite number in the half-open interval (`lo`, `hi`]."""

    def parse(text: str) -> float:
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
        if not (math.isfinite(value) and lo < value <= hi):
            raise argparse.ArgumentTypeError(f"must be a number in ({lo:g}, {hi:g}], got {text}")
        return value

    return parse
