"""A claim of the paper (or of ours), tested against the numbers: its text, whether it holds, the numbers.

Every verdict in the report is a :class:`Claim`, so a sentence and its evidence never drift apart, and a
claim the numbers cannot test (a controller missing, a failed run) is a :class:`Skipped` with its reason. A
:class:`Section` keeps its claims as objects among its lines until the page is written; the ``tables`` stage
also writes them as data (``tables/claims.json``: :func:`claims_json`), so whether a claim holds is collected,
not only printed.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Iterable, Union


@dataclass(frozen=True)
class Claim:
    text: str
    holds: bool
    numbers: str
    why: str = ""      # what the numbers mean for the verdict, when a sentence is owed

    def line(self) -> str:
        tail = f": {self.why}" if self.why else ""
        return f"- {self.text}: {verdict(self.holds)}{tail} ({self.numbers})."

    def data(self) -> dict:
        return {"text": self.text, "holds": bool(self.holds), "numbers": self.numbers, "why": self.why}


@dataclass(frozen=True)
class Skipped:
    text: str
    reason: str

    def line(self) -> str:
        return f"- {self.text}: not tested ({self.reason})."

    def data(self) -> dict:
        return {"text": self.text, "holds": None, "skipped": self.reason}


Block = Union[str, Claim, Skipped]


def verdict(ok: bool) -> str:
    return "**holds**" if ok else "**fails**"


def render(blocks: Iterable[Block]) -> list[str]:
    """The lines of ``blocks``: text as it is, a claim as its sentence."""
    return [b if isinstance(b, str) else b.line() for b in blocks]


@dataclass
class Section:
    """One part of the report: its title (a markdown heading, without the #s) and its blocks, in order."""

    key: str
    title: str
    blocks: list[Block] = field(default_factory=list)

    def lines(self) -> list[str]:
        return render(self.blocks)

    def claims(self) -> list[Claim | Skipped]:
        return [b for b in self.blocks if not isinstance(b, str)]


def slug(text: str) -> str:
    """A claim's stable name from its text (the same claim of another run or seed has the same one)."""
    return re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_")[:80]


def claims_json(sections: Iterable[Section]) -> dict:
    """``{"<section>/<claim>": {"text", "holds", "numbers", "why"}}`` of every claim, in order (a claim's name repeats
    only if its text does, then it is numbered)."""
    out: dict = {}
    for s in sections:
        for c in s.claims():
            name = f"{s.key}/{slug(c.text)}"
            n, base = 2, name
            while name in out:
                name, n = f"{base}_{n}", n + 1
            out[name] = c.data()
    return out
