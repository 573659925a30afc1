"""A seeded search for a spring attachment and Sect. V weights on which the Sect. V claims hold.

The mechanics and motor of the rig stay as they are (the course keeps them); what is searched is the
part of the rig that the course chose itself and a lab builds to order, the horizontal bar with its
two masses and the spring, together with the Sect. V design weights. The objective is the number of
the claims V.1-V.5 (:mod:`pendcon_course.facts.sect5`) that hold; ties are broken by how far the
failing ones miss (:func:`shortfall`).

Two stages, everything from one ``numpy.random.default_rng(seed)``:

1. **Spring attachments.** :func:`draw_spring` draws c, m0, L0, z_max and the bar's mass within
   :data:`SPRING_RANGES` (each with the reason for its range). Pole placement and H2 on the bar do
   not depend on the Sect. V weights, so every attachment is first scored on V.1 and V.2 alone, at
   a few seconds each.
2. **Weights.** For the best ``top`` attachments, ``tunings`` Sect. V weight sets are drawn
   (:func:`pendcon_course.facts.search.draw_sect5`: ``hinf_bar``'s W1/W2/W_d, the notch design's
   W1/W2 and its W_d with w_s near sqrt(c/m0)) and V.1-V.5 are checked with each.

3. **Refinement** (optional, separate runs): :func:`refine_bar` and :func:`refine_notch`, seeded local
   searches of one design's weights for criterion 1 (the pendulum-pole shift), keeping only steps that
   keep criterion 2 and, with ``--max-friction``, a controller that holds the kicked pendulum.

Run (single process; ``nice``; minutes)::

    nice -n 10 python -m pendcon_course.oscillatory.spring_search --seed 1 --springs 40 --top 4 \
        --tunings 12 --json spring_search.json
    nice -n 10 python -m pendcon_course.oscillatory.spring_search --refine-bar --seed 12 --steps 400 \
        --max-friction 0.15

Conventions as everywhere in the course: phi from the hanging position (pi = upright), psi absolute,
delta = psi - phi, u [V]; z [m] the spring deflection, SI units throughout.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time

import numpy as np

from ..parameters import PlantParameters

__all__ = ["SPRING_RANGES", "draw_spring", "bar_inertia", "shortfall", "search", "refine_bar", "refine_notch",
           "main"]

SPRING_RANGES = {
    "c": (3.0, 60.0, "N/m: soft extension springs of a lab kit; with m0 below, sqrt(c/m0) spans about "
                     "4.5-45 rad/s (0.7-7 Hz), an oscillation a student sees and a 1 kHz loop resolves"),
    "m0": (0.03, 0.15, "kg: brass or steel weights of 30-150 g, small against the 0.6 kg lower link"),
    "L0": (0.08, 0.20, "m: half length of the bar; 0.16-0.4 m overall stays inside the swept circle of "
                       "the 0.25 m lower link and its 0.36 m upper rod"),
    "z_max": (0.02, 0.06, "m: end stops of the spring travel, 2-6 cm, a fraction of the bar's half length"),
    "m_bar": (0.03, 0.06, "kg: an aluminium bar of 2 L0 length and 6-10 mm section"),
}
"""Range (low, high, unit and reason) of each drawn quantity of the spring attachment; c and m0 are
drawn log-uniform, the others uniform."""


def bar_inertia(m_bar: float, L0: float) -> float:
    """J_bar [kg m^2] of a thin bar of mass ``m_bar`` [kg] and length 2 ``L0`` [m] about its centre
    (on D1): m_bar (2 L0)^2 / 12."""
    return m_bar * (2.0 * L0) ** 2 / 12.0


def draw_spring(rng, base: PlantParameters) -> PlantParameters:
    """One spring attachment on ``base``'s mechanics (ranges :data:`SPRING_RANGES`), values to 4 digits."""
    r = SPRING_RANGES
    c = math.exp(rng.uniform(math.log(r["c"][0]), math.log(r["c"][1])))
    m0 = math.exp(rng.uniform(math.log(r["m0"][0]), math.log(r["m0"][1])))
    L0 = rng.uniform(*r["L0"][:2])
    z_max = rng.uniform(*r["z_max"][:2])
    m_bar = rng.uniform(*r["m_bar"][:2])
    ch = {"c": c, "m0": m0, "L0": L0, "z_max": z_max, "J_bar": bar_inertia(m_bar, L0)}
    return base.with_(**{k: float(f"{v:.4g}") for k, v in ch.items()})


def _log_over(x, limit):
    return max(0.0, math.log(x / limit)) if (x is not None and x > 0) else 5.0


def shortfall(facts) -> float:
    """How far the failing Sect. V facts miss, summed (0 when all hold): log-ratios of the deciding
    numbers to their thresholds (pole shift against 0.25, rho against 0.2 and 1, the notch / pole
    placement ratio against 0.5), a fixed 1 for a criterion 2 missed, 5 for a number missing."""
    from ..oscillatory.criteria import ALMOST_COMPLETE, MODERATE_SHIFT
    from ..facts.sect5 import HALF
    s = 0.0
    for f in facts:
        if f.holds:
            continue
        n = f.numbers
        if f.id == "V.1":
            s += 1.0
        elif f.id == "V.5":
            s += _log_over(n.get("ratio"), HALF)
        else:
            if "pole_shift" not in n:
                s += 5.0
                continue
            s += _log_over(n["pole_shift"], MODERATE_SHIFT) + (0.0 if n["criterion_2"] else 1.0)
            rho = n.get("rho")
            if f.id == "V.2":
                s += _log_over(ALMOST_COMPLETE, rho) if rho else 0.0
            elif f.id == "V.3":
                s += (_log_over(ALMOST_COMPLETE, rho) + _log_over(rho, 1.0)) if rho else 5.0
            else:
                s += _log_over(rho, ALMOST_COMPLETE) if rho else 5.0
    return s


def _tracking(tuning, p: PlantParameters):
    """``tuning`` with the notch's w_s moved to sqrt(c/m0) of ``p`` (d_N, w_d kept)."""
    notch = dict(tuning.notch) | {"w_s": round(math.sqrt(p.c / p.m0), 4)}
    return tuning.with_(notch=tuple(notch.items()))


def _key(facts):
    return (sum(f.holds for f in facts), -shortfall(facts))


def _brief(facts) -> dict:
    out = {}
    for f in facts:
        n = f.numbers
        keep = ("pole_shift", "spring_damping", "phi_spring_amplitude", "friction_amplitude", "rho",
                "criterion_3", "ratio", "error")
        out[f.id] = {"holds": f.holds, **{k: n[k] for k in keep if k in n}}
    return out


def search(seed: int = 1, springs: int = 40, top: int = 4, tunings: int = 12, base: PlantParameters | None = None,
           given=(), log=None) -> dict:
    """Both stages (module docstring) from ``numpy.random.default_rng(seed)``; the course's own
    attachment is candidate 0, the attachments ``given`` (dicts of spring fields) follow, then the
    ``springs`` draws. Returns a JSON-able record with the best set."""
    from .. import parameters
    from ..facts import check_all
    from ..facts.context import COURSE_TUNING
    from ..facts.search import draw_sect5

    rng = np.random.default_rng(seed)
    base = parameters.COURSE if base is None else base
    t0 = time.perf_counter()
    cands = [base] + [base.with_(**g) for g in given] + [draw_spring(rng, base) for _ in range(springs)]
    stage1 = []
    for i, p in enumerate(cands):
        f = check_all(p, COURSE_TUNING, ids=("V.1", "V.2"))
        stage1.append((_key(f), i, p, f))
        if log:
            log(f"stage 1 #{i} c={p.c:g} m0={p.m0:g} L0={p.L0:g} z_max={p.z_max:g}: "
                f"V.1 {f[0].holds} V.2 {f[1].holds} rho_pp {f[1].numbers.get('rho')}")
    stage1.sort(key=lambda r: (r[0], -r[1]), reverse=True)
    stage2 = []
    for key1, i, p, _ in stage1[:top]:
        # hinf_bar (V.3) and hinf_notch (V.4, V.5) are separate designs: each keeps its own best draw
        best = {"bar": None, "notch": None}
        for j in range(tunings + 1):
            t = _tracking(COURSE_TUNING, p) if j == 0 else draw_sect5(rng, COURSE_TUNING, p)
            for part, ids in (("bar", ("V.3",)), ("notch", ("V.4", "V.5"))):
                f = check_all(p, t, ids=ids)
                if best[part] is None or _key(f) > _key(best[part][1]):
                    best[part] = (t, f)
            if log:
                log(f"stage 2 #{i} draw {j}: V.3 {best['bar'][1][0].holds} (shortfall "
                    f"{shortfall(best['bar'][1]):.3f}), V.4/V.5 {[x.holds for x in best['notch'][1]]} "
                    f"(shortfall {shortfall(best['notch'][1]):.3f})")
            if all(x.holds for x in best["bar"][1] + best["notch"][1]):
                break
        tb, tn = best["bar"][0], best["notch"][0]
        tuning = COURSE_TUNING.with_(bar=tb.bar, notch_weights=tn.notch_weights, notch=tn.notch)
        stage2.append({"candidate": i, "params": p, "tuning": tuning,
                       "facts": check_all(p, tuning, ids=tuple(f"V.{k}" for k in range(1, 6)))})
    stage2.sort(key=lambda r: _key(r["facts"]), reverse=True)
    spring = ("c", "m0", "L0", "z_max", "J_bar")

    def rec(r):
        return {"candidate": r["candidate"], "hold": sum(f.holds for f in r["facts"]),
                "shortfall": shortfall(r["facts"]), "spring": {k: getattr(r["params"], k) for k in spring},
                "tuning": {k: v for k, v in r["tuning"].as_dict().items() if k in ("bar", "notch_weights", "notch")},
                "facts": _brief(r["facts"])}

    return {"seed": seed, "springs": springs, "top": top, "tunings": tunings,
            "seconds": round(time.perf_counter() - t0, 1),
            "stage1": [{"candidate": i, "hold": k[0], "shortfall": -k[1],
                        "spring": {n: getattr(p, n) for n in spring}} for k, i, p, _ in stage1],
            "stage2": [rec(r) for r in stage2], "best": rec(stage2[0])}


REFINED = ("k1", "k2", "w_N", "W_d", "w_N2", "w_Z1")
"""The ``hinf_bar`` weights that :func:`refine_bar` moves (w_N1, the integrator-like pole, is kept)."""


def _refine(start, propose, design, check, p, steps, max_friction, log, describe):
    """The local search :func:`refine_bar` and :func:`refine_notch` share.

    From ``start``, ``propose(state)`` draws a candidate; ``design(candidate)`` is its controller. A
    candidate is kept when the design exists, its spring damping meets criterion 2, its largest
    pendulum-pole shift is smaller than the kept one's and (with ``max_friction`` [rad]) its friction
    limit cycle after a 0.02 rad kick is at most that amplitude. Whenever a kept state's shift is within
    criterion 1, ``check(state)`` runs the claims in full; the search stops when all of them hold.
    Returns (state, shift, steps taken, all hold, the last facts checked or None)."""
    from .criteria import MODERATE_SHIFT, SMALL_DAMPING, friction_amplitude, pendulum_pole_shift, spring_mode

    def score(c):
        try:
            K = design(c)
            return K, pendulum_pole_shift(K, p), spring_mode(K, p).damping
        except (ValueError, ArithmeticError, RuntimeError):
            return None, math.inf, -1.0

    state, facts = start, None
    _, shift, _ = score(state)
    for i in range(steps):
        cand = propose(state)
        K, s, d = score(cand)
        if not (0 < d <= SMALL_DAMPING and s < shift):
            continue
        if max_friction is not None:
            try:
                a = friction_amplitude(K, p)
            except (ValueError, ArithmeticError, RuntimeError):
                continue
            if not a <= max_friction:           # nan (it falls) fails too
                continue
        state, shift = cand, s
        if log:
            log(f"refine step {i}: shift {s:.3f}, spring damping {d:.4f}, {describe(state)}")
        if s <= MODERATE_SHIFT:
            facts = check(state)
            if log:
                log(f"    {', '.join(f'{f.id} {f.holds}' for f in facts)}: {_brief(facts)}")
            if all(f.holds for f in facts):
                return state, shift, i + 1, True, facts
    return state, shift, steps, False, facts


def _scaled(w, rng, step):
    """``w`` with every weight of :data:`REFINED` multiplied by exp(N(0, ``step``)), 5 digits."""
    return w.with_(**{k: float(f"{getattr(w, k) * math.exp(rng.normal(0.0, step)):.5g}") for k in REFINED})


def refine_bar(params: PlantParameters | None = None, start=None, seed: int = 11, steps: int = 400,
               step: float = 0.5, max_friction: float | None = None, log=None) -> dict:
    """A seeded local search on ``hinf_bar``'s weights for criterion 1 (V.3), after :func:`search`.

    From ``start`` (default :data:`~pendcon_course.oscillatory.designs.BAR_WEIGHTS`), each step multiplies
    every weight of :data:`REFINED` by exp(N(0, ``step``)) (``numpy.random.default_rng(seed)``) and keeps
    the new set when the design exists, its spring damping meets criterion 2 and its largest pendulum-pole
    shift (:func:`~pendcon_course.oscillatory.criteria.pendulum_pole_shift`, linear: fast) is smaller.
    Whenever a kept set has a shift within criterion 1, V.3 is checked in full (nonlinear runs); the
    search stops at the first set on which V.3 holds. With ``max_friction`` [rad], a step is kept only
    if the controller also holds the pendulum after a 0.02 rad kick with a Coulomb limit cycle of at
    most that amplitude (:func:`~pendcon_course.oscillatory.criteria.friction_amplitude`: a nonlinear
    run, made only for steps that lower the shift). Returns ``{"weights", "shift", "steps", "holds",
    "facts"}`` (the last kept set when none holds)."""
    from .. import parameters as prm
    from ..facts import check_all
    from ..facts.context import COURSE_TUNING
    from .designs import BAR_WEIGHTS, hinf_bar

    p = prm.COURSE if params is None else params
    rng = np.random.default_rng(seed)
    best, shift, n, holds, facts = _refine(
        BAR_WEIGHTS if start is None else start, lambda w: _scaled(w, rng, step),
        lambda w: hinf_bar(w, params=p).K,
        lambda w: check_all(p, COURSE_TUNING.with_(bar=w), ids=("V.3",)),
        p, steps, max_friction, log, str)
    return {"weights": best.as_dict(), "shift": shift, "steps": n, "holds": holds,
            "facts": _brief(facts) if facts else None}


def refine_notch(params: PlantParameters | None = None, seed: int = 13, steps: int = 300, step: float = 0.3,
                 max_friction: float | None = 0.15, max_d_N: float = 0.5, log=None) -> dict:
    """:func:`refine_bar`'s local search for ``hinf_notch`` (V.4 with V.5): the six W1/W2 weights of
    :data:`REFINED` (``W_d`` is unused by the notch design) and the notch's w_d by exp(N(0, ``step``)),
    d_N likewise but at most ``max_d_N`` (the paper: "relatively small"), w_s by exp(N(0, 0.03)) within
    0.95..1.05 sqrt(c/m0); kept when the spring damping meets criterion 2, the shift falls and (with
    ``max_friction`` [rad]) the friction cycle stays within it; V.4 and V.5 checked in full whenever the
    shift is within criterion 1; stops when both hold."""
    from .. import parameters as prm
    from ..facts import check_all
    from ..facts.context import COURSE_TUNING
    from .designs import NOTCH_DEFAULTS, NOTCH_WEIGHTS, hinf_notch

    p = prm.COURSE if params is None else params
    rng = np.random.default_rng(seed)
    w0 = math.sqrt(p.c / p.m0)

    def propose(state):
        w, n = state
        cw = _scaled(w, rng, step)
        return cw, {"w_s": float(f"{min(max(n['w_s'] * math.exp(rng.normal(0.0, 0.03)), 0.95 * w0), 1.05 * w0):.5g}"),
                    "d_N": float(f"{min(n['d_N'] * math.exp(rng.normal(0.0, step)), max_d_N):.4g}"),
                    "w_d": float(f"{n['w_d'] * math.exp(rng.normal(0.0, step)):.5g}")}

    (w, n), shift, k, holds, facts = _refine(
        (NOTCH_WEIGHTS, dict(NOTCH_DEFAULTS)), propose,
        lambda st: hinf_notch(weights=st[0], params=p, **st[1]).K,
        lambda st: check_all(p, COURSE_TUNING.with_(notch_weights=st[0], notch=tuple(st[1].items())),
                             ids=("V.4", "V.5")),
        p, steps, max_friction, log, lambda st: f"{st[0]}, {st[1]}")
    return {"weights": w.as_dict(), "notch": n, "shift": shift, "steps": k, "holds": holds,
            "facts": _brief(facts) if facts else None}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pendcon_course.oscillatory.spring_search",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--springs", type=int, default=40, help="spring attachments drawn in stage 1")
    ap.add_argument("--top", type=int, default=4, help="attachments whose weights are drawn in stage 2")
    ap.add_argument("--tunings", type=int, default=12, help="weight draws per attachment in stage 2")
    ap.add_argument("--spring", action="append", default=[], metavar="c=..,m0=..,L0=..,z_max=..",
                    help="an attachment of your own to score too (repeatable; fields as parameters.py)")
    ap.add_argument("--refine-bar", action="store_true",
                    help="instead: refine hinf_bar's weights for criterion 1 on the course rig (refine_bar)")
    ap.add_argument("--refine-notch", action="store_true",
                    help="instead: refine the notch design for V.4 with V.5 on the course rig (refine_notch)")
    ap.add_argument("--steps", type=int, default=400, help="steps of --refine-bar / --refine-notch")
    ap.add_argument("--max-friction", type=float, default=None, metavar="RAD",
                    help="--refine-bar keeps only controllers whose friction limit cycle is at most RAD")
    ap.add_argument("--json", help="write the search record (strict JSON) here")
    a = ap.parse_args(argv)
    if a.refine_notch:
        r = refine_notch(seed=a.seed, steps=a.steps, max_friction=a.max_friction,
                         log=lambda s: print(s, file=sys.stderr, flush=True))
        print(json.dumps(r))
        return 0
    if a.refine_bar:
        r = refine_bar(seed=a.seed, steps=a.steps, max_friction=a.max_friction,
                       log=lambda s: print(s, file=sys.stderr, flush=True))
        print(json.dumps(r))
        return 0
    given = []
    for text in a.spring:
        try:
            g = {k.strip(): float(v) for k, v in (item.split("=") for item in text.split(","))}
        except ValueError:
            print(f"error: --spring {text!r}: expected name=number pairs separated by commas", file=sys.stderr)
            return 2
        bad = set(g) - {"c", "m0", "L0", "z_max", "J_bar"}
        if bad:
            print(f"error: --spring {text!r}: unknown field(s) {', '.join(sorted(bad))} "
                  f"(use c, m0, L0, z_max, J_bar)", file=sys.stderr)
            return 2
        given.append(g)
    res = search(a.seed, a.springs, a.top, a.tunings, given=given,
                 log=lambda s: print(s, file=sys.stderr, flush=True))
    b = res["best"]
    print(f"best: candidate {b['candidate']}: {b['hold']} of 5 Sect. V claims hold (shortfall "
          f"{b['shortfall']:.3f}; {res['seconds']} s, seed {a.seed}); spring {b['spring']}")
    print(json.dumps(b["tuning"]))
    if a.json:
        from ..report import write_json
        write_json(a.json, res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
