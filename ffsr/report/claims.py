"""A claim of the paper (or of ours), tested against the numbers: its text, its state, the numbers.

Every verdict in the report is a :class:`Claim`, so a sentence and its evidence never drift apart, and a
claim the numbers cannot test (a controller missing, a failed run) is a :class:`Skipped` with its reason. A
:class:`Section` keeps its claims as objects among its lines until the page is written; the ``tables`` stage
also writes them as data (``tables/claims.json``: :func:`claims_json`), so whether a claim holds is collected,
not only printed.

A claim is in one of four states (docs/statistics.md, "Four states"): it **holds**; it is **contradicted** (the
numbers go the other way: significantly, where a test decides it, or in the one run's numbers, where the claim
compares one deterministic run); it is **tied** (the difference lies inside the stated margin: an equivalence the
numbers show, or an exact tie); or it is **not shown** (a test that decides neither way). ``holds`` is the first
state as a bool, for the counts.
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Iterable, Union

HOLDS, CONTRADICTED, TIED, NOT_SHOWN = "holds", "contradicted", "tied", "not shown"
STATES = (HOLDS, CONTRADICTED, TIED, NOT_SHOWN)


def combined(states: Iterable[str]) -> str:
    """The state of a claim that needs every one of ``states`` to hold: contradicted where any part is, else not shown
    where any part is, else tied where any part is, else holds."""
    states = set(states)
    return next((s for s in (CONTRADICTED, NOT_SHOWN, TIED) if s in states), HOLDS)


@dataclass(frozen=True)
class Claim:
    text: str
    holds: bool
    numbers: str
    why: str = ""      # what the numbers mean for the verdict, when a sentence is owed
    state: str = ""    # one of STATES; empty: holds, or contradicted (a claim on one deterministic run)
    counted: tuple[int, int] = ()   # (k, n): a claim that counts n training seeds itself, k of them holding it

    def __post_init__(self):
        state = state_of({"state": self.state, "holds": self.holds})
        if state not in STATES or (state == HOLDS) != bool(self.holds):
            raise ValueError(f"claim {self.text!r}: state {state!r} with holds={self.holds}")
        object.__setattr__(self, "state", state)

    def line(self) -> str:
        tail = f": {self.why}" if self.why else ""
        return f"- {self.text}: **{self.state}**{tail} ({self.numbers})."

    def data(self) -> dict:
        return {"text": self.text, "holds": bool(self.holds), "state": self.state, "numbers": self.numbers,
                "why": self.why} | ({"counted": list(self.counted)} if self.counted else {})


@dataclass(frozen=True)
class Skipped:
    text: str
    reason: str

    def line(self) -> str:
        return f"- {self.text}: not tested ({self.reason})."

    def data(self) -> dict:
        return {"text": self.text, "holds": None, "skipped": self.reason}


Block = Union[str, Claim, Skipped]


def state_of(data: dict) -> str:
    """The state of a claim written as data (:meth:`Claim.data`, claims.json; an entry without one: holds or
    contradicted, as :class:`Claim` reads its bool)."""
    return data.get("state") or (HOLDS if data["holds"] else CONTRADICTED)


def seeds_word(k: int, n: int, states: str) -> str:
    """The verdict over n seeds of which k hold a claim (``states``: the others' states, for "not reproduced")."""
    return "reproduced" if k == n else f"not reproduced: {states}" if k == 0 else "depends on the seed"


def render(blocks: Iterable[Block]) -> list[str]:
    """The lines of ``blocks``: text as it is, a claim as its sentence."""
    return [b if isinstance(b, str) else b.line() for b in blocks]


@dataclass
class Section:
    """One part of the report: its title (a markdown heading, without the #s) and its blocks, in order."""

    key: str
    title: str
    blocks: list[Block] = field(default_factory=list)
    pooled: int = 0    # S > 1: each claim is one test over S training seeds together, not one seed's

    def lines(self) -> list[str]:
        return render(self.blocks)

    def claims(self) -> list[Claim | Skipped]:
        return [b for b in self.blocks if not isinstance(b, str)]


def slug(text: str) -> str:
    """A claim's stable name from its text (the same claim of another run or seed has the same one)."""
    return re.sub(r"[^a-z0-9]+", "_", text.lower()).strip("_")[:80]


def claims_json(sections: Iterable[Section]) -> dict:
    """``{"<section>/<claim>": {"text", "holds", "state", "numbers", "why"}}`` of every claim, in order (a claim's name
    repeats only if its text does, then it is numbered); ``"pooled": S`` on a claim tested over S seeds together."""
    out: dict = {}
    for s in sections:
        for c in s.claims():
            name = f"{s.key}/{slug(c.text)}"
            n, base = 2, name
            while name in out:
                name, n = f"{base}_{n}", n + 1
            out[name] = c.data() | ({"pooled": s.pooled} if s.pooled > 1 else {})
    return out
