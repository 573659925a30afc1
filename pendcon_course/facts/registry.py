"""The registry of the paper's claims: one :class:`Claim` per sentence of the paper that can be checked.

A claim has an ``id`` ("III.2": section and number), the ``claim`` as the paper makes it (in the
course's words), a ``definition`` a reader can check (which controller, which plant, which run, which
threshold), and a function ``check(ctx) -> (holds, numbers)`` that computes the deciding numbers on
the parameter set of a :class:`~pendcon_course.facts.context.FactsContext`. The section modules
(:mod:`.sect2` ... :mod:`.sect5`) register their claims with :func:`claim` at import.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

__all__ = ["Claim", "Fact", "claim", "CLAIMS"]


@dataclass(frozen=True)
class Claim:
    """One checkable claim of the paper (see the module docstring)."""

    id: str
    claim: str
    definition: str
    check: Callable


@dataclass
class Fact:
    """A claim checked on one parameter set: ``holds`` and the ``numbers`` that decide it (JSON-able;
    a number that cannot be computed is None, with its reason under ``numbers["why_null"]``)."""

    id: str
    claim: str
    definition: str
    holds: bool
    numbers: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """The CONTRACT entry ``{"id", "claim", "holds", "numbers"}`` plus the definition."""
        return {"id": self.id, "claim": self.claim, "holds": bool(self.holds), "numbers": self.numbers,
                "definition": self.definition}


CLAIMS: list[Claim] = []
"""Every registered claim, in registration (= paper) order."""


def claim(id: str, text: str, definition: str):
    """Decorator: register ``check(ctx) -> (holds, numbers)`` as the claim ``id``."""
    def deco(fn):
        if any(c.id == id for c in CLAIMS):
            raise ValueError(f"claim {id} registered twice")
        CLAIMS.append(Claim(id, text, definition, fn))
        return fn
    return deco
