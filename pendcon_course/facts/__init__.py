"""The paper's claims, checked one by one on any parameter set (``python -m pendcon_course facts``).

Every claim of the paper that a simulation can decide is registered once (:mod:`.registry`), one
module per paper section (:mod:`.sect2` the IdHFDyn, :mod:`.sect3` pole placement / LQ / H2,
:mod:`.sect4` H-infinity and mu, :mod:`.sect5` the spring), each with an id such as ``"III.2"``, the
claim in words, a definition a reader can check, and the numbers that decide it. :func:`check_all`
evaluates them on one :class:`~pendcon_course.parameters.PlantParameters` (designs and runs shared
through one :class:`~.context.FactsContext`); the result is the CONTRACT's JSON
``{"rig": name, "facts": [{"id", "claim", "holds", "numbers"}, ...]}`` (strict JSON: a number that
cannot be computed is null, with its reason in ``numbers["why_null"]``).

Examples
--------
>>> from pendcon_course.facts import CLAIMS
>>> [c.id for c in CLAIMS][:3]
['II.1', 'II.2', 'II.3']
"""
from __future__ import annotations

from ..parameters import PlantParameters
from . import sect2, sect3, sect4, sect5  # noqa: F401 - they register the claims
from .context import COURSE_TUNING, FactsContext, Tuning
from .registry import CLAIMS, Claim, Fact

__all__ = ["check_all", "check", "CLAIMS", "Claim", "Fact", "Tuning", "COURSE_TUNING", "FactsContext",
           "facts_json", "facts_text", "summary_counts"]


def _strict(numbers: dict) -> dict:
    from ..report import strict_json
    clean, reasons = strict_json(numbers)
    if reasons:
        clean["why_null"] = reasons
    return clean


def check(claim: Claim, ctx: FactsContext) -> Fact:
    """Check one claim on the context's rig; a design or run that cannot be made counts as the claim
    failing, with the one-line reason in ``numbers["error"]``."""
    try:
        holds, numbers = claim.check(ctx)
    except (ValueError, ArithmeticError, RuntimeError) as exc:
        holds, numbers = False, {"error": f"{type(exc).__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"}
    return Fact(claim.id, claim.claim, claim.definition, bool(holds), _strict(numbers))


def check_all(params: PlantParameters, tuning: Tuning = COURSE_TUNING, ids=None,
              ctx: FactsContext | None = None) -> list[Fact]:
    """Every registered claim (or those in ``ids``) checked on ``params`` with the Sect. IV-V
    ``tuning``, in the paper's order."""
    ctx = FactsContext(params, tuning) if ctx is None else ctx
    return [check(c, ctx) for c in CLAIMS if ids is None or c.id in ids]


def facts_json(facts: list[Fact], rig: str, seconds: float | None = None, tuning: Tuning | None = None) -> dict:
    """The CONTRACT's ``facts --json`` object."""
    out = {"rig": rig, "facts": [f.as_dict() for f in facts], "holds": sum(f.holds for f in facts),
           "of": len(facts)}
    if tuning is not None:
        out["tuning"] = tuning.as_dict()
    if seconds is not None:
        out["seconds"] = round(seconds, 2)
    return out


def summary_counts(facts: list[Fact]) -> dict:
    """{"holds": n, "of": m, "failing": [ids]}."""
    return {"holds": sum(f.holds for f in facts), "of": len(facts),
            "failing": [f.id for f in facts if not f.holds]}


def _scalars(numbers: dict, prefix: str = "", depth: int = 1):
    for k, v in numbers.items():
        if k == "why_null":
            continue
        if isinstance(v, float):
            yield f"{prefix}{k}={v:.3g}"
        elif isinstance(v, (bool, int, str)) or v is None:
            yield f"{prefix}{k}={v}"
        elif isinstance(v, dict) and depth > 0:
            yield from _scalars(v, f"{prefix}{k}.", depth - 1)


def _short_numbers(numbers: dict, limit: int = 160) -> str:
    s = ", ".join(_scalars(numbers))
    return s if len(s) <= limit else s[: limit - 3] + "..."


def facts_text(facts: list[Fact], rig: str) -> str:
    """A table for people: id, holds, the claim, the deciding numbers (scalars only; --json has all)."""
    lines = [f"facts of the paper on rig {rig!r}: {sum(f.holds for f in facts)} of {len(facts)} hold", ""]
    for f in facts:
        lines.append(f"{f.id:6s} {'holds' if f.holds else 'FAILS'}  {f.claim}")
        nums = _short_numbers(f.numbers)
        if nums:
            lines.append(f"{'':13s}{nums}")
    return "\n".join(lines)
