"""Signed numbers in the report's sentences: a change keeps its sign, a zero never prints as "-0"."""
from __future__ import annotations


def signed(x: float, fmt: str = ".3g") -> str:
    """``x`` with its sign in format ``fmt``; a value that rounds to zero in that format prints as "0"."""
    text = f"{x + 0.0:+{fmt}}"       # + 0.0 turns a negative zero into zero
    if x != x:
        return text.lstrip("+")       # nan
    unit = text[len(text.rstrip("%")):]
    return "0" + unit if float(text.rstrip("%")) == 0 else text


def signed_percent(fraction: float, space: bool = True) -> str:
    """A relative change as a signed percentage: whole percent from 1 % on, one decimal below it (-0.3 %, not -0 %)."""
    percent = fraction * 100
    fmt = ".0f" if abs(percent) >= 0.95 else ".1f"
    return signed(percent, fmt) + (" %" if space else "%")
