"""A claim of the paper (or of ours), tested against the numbers: its text, whether it holds, the numbers.

Every verdict in the report is a :class:`Claim`, so a sentence and its evidence never drift apart, and a
claim the numbers cannot test (a controller missing, a failed run) is a :class:`Skipped` with its reason.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable


@dataclass(frozen=True)
class Claim:
    text: str
    holds: bool
    numbers: str
    why: str = ""      # what the numbers mean for the verdict, when a sentence is owed

    def line(self) -> str:
        tail = f": {self.why}" if self.why else ""
        return f"- {self.text}: {verdict(self.holds)}{tail} ({self.numbers})."


@dataclass(frozen=True)
class Skipped:
    text: str
    reason: str

    def line(self) -> str:
        return f"- {self.text}: not tested ({self.reason})."


def verdict(ok: bool) -> str:
    return "**holds**" if ok else "**fails**"


def render(claims: Iterable[Claim | Skipped]) -> list[str]:
    return [c.line() for c in claims]
