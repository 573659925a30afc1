"""A seeded search for a rig on which every claim of the paper holds, with Sect. IV-V retuned per rig.

Two stages, both with :func:`pendcon_course.facts.check_all` as the objective (the number of claims
that hold):

1. **Rigs.** Candidate parameter sets are drawn around a start set (default: the course's, its
   strong-motor variant and :data:`~pendcon_course.parameters.SHORT_LINK_CANDIDATE`): each of
   m1, l1, J1S, L, m2, l2, J2S log-uniform within ``spread`` of the start value, c_a log-uniform in
   0.1..0.5 N m/A, the Coulomb friction of D1 within 0.5..2 x; implausible sets are redrawn (l1 >= L,
   or J2S below 0.3 x that of a thin rod of length 2 l2). Each candidate is scored on the claims that
   do not depend on the Sect. IV-V tuning (Sect. II and III).
2. **Retuning.** For the best ``top`` candidates the Sect. IV design settings (H-infinity and mu
   weights, D-K options) and the Sect. V settings (``hinf_bar`` weights, the notch weight) are drawn
   ``tunings`` times each (:func:`draw_sect4`, :func:`draw_sect5`; the course's own first); Sect. IV
   and V are tuned separately (they share no design), each keeping the draw with the most claims of
   its section holding.

Everything comes from one ``numpy.random.default_rng(seed)``, so a run is reproducible from its seed
and arguments. An instructor can start it from the rig of their own (``--start FILE`` takes a rig
profile). Run (single process; minutes, not hours)::

    nice -n 10 python -m pendcon_course.facts.search --seed 1 --rigs 24 --top 3 --tunings 10 \
        --out paper_facts.toml --json search.json

``--tradeoff`` prints instead the Sect. IV weight grid (:func:`tradeoff_sect4`): the T_i roll-off, the
all-pass degradation of H-infinity, mu's nominal performance and its robust performance over the
H-infinity and mu weights (with the former W_d = 30 the last two did not hold together on the
course's rig; with the course's W_d = 1000 they do).
"""
from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from ..parameters import NOMINAL, SHORT_LINK_CANDIDATE, STRONG_MOTOR, PlantParameters
from . import check_all, facts_json, summary_counts
from .context import COURSE_TUNING, FactsContext, Tuning, course_parameters
from .registry import CLAIMS

__all__ = ["draw_rig", "draw_sect4", "draw_sect5", "retune", "search", "write_profile", "main",
           "tradeoff_sect4", "MECHANICS", "STARTS", "HINF_GRID", "MU_GRID"]

MECHANICS = ("m1", "l1", "J1S", "L", "m2", "l2", "J2S")
"""The mechanical parameters drawn in stage 1 (besides c_a and r_phi_c)."""
STARTS = {"course": course_parameters(), "strong_motor": STRONG_MOTOR, "short_link": SHORT_LINK_CANDIDATE}
"""The bundled parameter sets the search starts from."""
UNTUNED = tuple(c.id for c in CLAIMS if c.id.startswith(("II.", "III.")))
SECT4 = tuple(c.id for c in CLAIMS if c.id.startswith("IV."))
SECT5 = tuple(c.id for c in CLAIMS if c.id.startswith("V."))


def _logu(rng, lo, hi):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def plausible(p: PlantParameters) -> bool:
    """A lab rig: S1 inside the lower link (l1 < L), J2S at least 0.3 x a thin rod of length 2 l2."""
    return p.l1 < p.L and p.J2S >= 0.3 * p.m2 * (2 * p.l2) ** 2 / 12


def draw_rig(rng, start: PlantParameters, spread: float = 1.3) -> PlantParameters:
    """One stage-1 candidate around ``start`` (see the module docstring)."""
    for _ in range(1000):
        ch = {n: getattr(start, n) * _logu(rng, 1 / spread, spread) for n in MECHANICS}
        ch["c_a"] = _logu(rng, 0.1, 0.5)
        ch["r_phi_c"] = start.r_phi_c * _logu(rng, 0.5, 2.0)
        p = start.with_(**{k: float(f"{v:.5g}") for k, v in ch.items()})
        if plausible(p):
            return p
    raise RuntimeError("no plausible rig drawn in 1000 tries: spread too large for the start set")


def draw_sect4(rng, base: Tuning) -> Tuning:
    """Random Sect. IV settings: H-infinity k1 200..1000, k2 1e4..6e4 V/rad, w_N 50..150 rad/s (the
    W2 corner that sets the T_i roll-off), W_d 15..2000 V (log-uniform: from where the output
    disturbance dominates the cost to where the input disturbance does, see ``robust/weights.py``);
    mu weights = H-infinity's with k1, k2 scaled by 1..3 and w_N by 0.3..1; D-K with 0.5 % or 2 %
    suboptimal K steps, D-scales of order <= 2 or <= 4."""
    h = base.hinf.with_(k1=_logu(rng, 200, 1000), k2=_logu(rng, 1e4, 6e4), w_N=_logu(rng, 50, 150),
                        W_d=_logu(rng, 15, 2000))
    s = _logu(rng, 1.0, 3.0)
    m = h.with_(k1=h.k1 * s, k2=h.k2 * s * _logu(rng, 0.5, 2.0), w_N=h.w_N * _logu(rng, 0.3, 1.0))
    opts = (("suboptimal", float(rng.choice([0.005, 0.02]))), ("max_order", int(rng.choice([2, 4]))))
    return base.with_(hinf=h, mu=m, mu_options=opts)


def draw_sect5(rng, base: Tuning, params: PlantParameters) -> Tuning:
    """Random Sect. V settings, each weight set complete (Sect. IV's are not touched): ``hinf_bar``
    k1 200..1000, k2 1e3..3e4 V/rad, w_N 2..50 rad/s (the W2 corner that keeps |T_i| small near the
    spring, as the paper asks), W_d 10..60 V; the notch design's k1, k2, w_N likewise, its W_d with
    w_s 0.95..1.05 x sqrt(c/m0), d_N 0.1..0.5 (the paper: 0.3), w_d 50..1000 V (all log-uniform but
    w_s and d_N)."""
    def weights(w):
        return w.with_(k1=round(_logu(rng, 200, 1000), 1), k2=round(_logu(rng, 1e3, 3e4), 0),
                       w_N=round(_logu(rng, 2, 50), 3), W_d=round(_logu(rng, 10, 60), 2))
    bar, nw = weights(base.bar), weights(base.notch_weights)
    ws = math.sqrt(params.c / params.m0) * rng.uniform(0.95, 1.05)
    notch = (("w_s", round(ws, 4)), ("d_N", round(rng.uniform(0.1, 0.5), 3)), ("w_d", round(_logu(rng, 50, 1000), 1)))
    return base.with_(bar=bar, notch_weights=nw, notch=notch)


def _score(facts) -> int:
    return sum(f.holds for f in facts)


def retune(params: PlantParameters, rng, tunings: int = 10, base: Tuning = COURSE_TUNING, log=None):
    """(tuning, facts) after retuning Sect. IV and V on ``params`` (module docstring, stage 2)."""
    best = base
    for ids, draw, merge in ((SECT4, lambda: draw_sect4(rng, base), ("hinf", "mu", "mu_options")),
                             (SECT5, lambda: draw_sect5(rng, base, params), ("bar", "notch_weights", "notch"))):
        top_t, top_s = base, _score(check_all(params, base, ids=ids))
        for _ in range(tunings):
            t = draw()
            s = _score(check_all(params, t, ids=ids))
            if log:
                log(f"    {ids[0][:-2]} tuning: {s} of {len(ids)}")
            if s > top_s:
                top_t, top_s = t, s
            if top_s == len(ids):
                break
        best = best.with_(**{k: getattr(top_t, k) for k in merge})
    return best, check_all(params, best)


def search(seed: int = 0, rigs: int = 24, top: int = 3, tunings: int = 10, starts=None, spread: float = 1.3,
           log=None) -> dict:
    """Both stages (module docstring); returns a JSON-able record with the best rig's facts."""
    rng = np.random.default_rng(seed)
    starts = dict(STARTS if starts is None else starts)
    t0 = time.perf_counter()
    cands = [(n, p) for n, p in starts.items()]
    names = list(starts)
    for i in range(rigs):
        sname = names[i % len(names)]
        cands.append((f"draw{i}<{sname}", draw_rig(rng, starts[sname], spread)))
    stage1 = []
    for name, p in cands:
        f = check_all(p, COURSE_TUNING, ids=UNTUNED)
        stage1.append({"name": name, "params": p, "untuned_hold": _score(f), "failing": summary_counts(f)["failing"]})
        if log:
            log(f"stage 1 {name}: {_score(f)} of {len(UNTUNED)} (II, III) hold; failing {summary_counts(f)['failing']}")
    stage1.sort(key=lambda r: -r["untuned_hold"])
    stage2 = []
    for r in stage1[:top]:
        tuning, facts = retune(r["params"], rng, tunings, log=log)
        stage2.append({"name": r["name"], "params": r["params"], "tuning": tuning, "facts": facts,
                       "hold": _score(facts)})
        if log:
            log(f"stage 2 {r['name']}: {_score(facts)} of {len(facts)} hold; failing {summary_counts(facts)['failing']}")
    stage2.sort(key=lambda r: -r["hold"])
    best = stage2[0]
    return {"seed": seed, "rigs": rigs, "top": top, "tunings": tunings, "spread": spread,
            "seconds": round(time.perf_counter() - t0, 1),
            "stage1": [{k: (v.as_dict() if k == "params" else v) for k, v in r.items()} for r in stage1],
            "stage2": [{"name": r["name"], "hold": r["hold"], "of": len(r["facts"]),
                        "failing": summary_counts(r["facts"])["failing"], "params": r["params"].as_dict(),
                        "tuning": r["tuning"].as_dict()} for r in stage2],
            "best": {"name": best["name"], "params": best["params"], "tuning": best["tuning"],
                     "facts": facts_json(best["facts"], best["name"], tuning=best["tuning"])}}


HINF_GRID = {"k1": (400.0, 500.0, 800.0), "W_d": (30.0, 300.0, 1000.0), "k2": (1.2e4, 4e4), "w_N": (10.0, 100.0)}
"""The H-infinity weights of :func:`tradeoff_sect4` (each changed from the course's defaults): the
former defaults (k1 400, W_d 30, k2 1.2e4, w_N 10), the W2 corner that gives about -80 dB/decade, and
the disturbance weight W_d that decides which channel the cost is about."""
MU_GRID = {"k1": (400.0, 500.0, 650.0, 800.0), "W_d": (30.0, 300.0, 1000.0)}
"""The mu performance weights of :func:`tradeoff_sect4` (W2 at the course's k2 = 4e4, w_N = 100)."""


def tradeoff_sect4(params: PlantParameters = NOMINAL, log=None) -> dict:
    """The Sect. IV trade-off on ``params``: each H-infinity design of :data:`HINF_GRID` (T_i roll-off,
    6 V IAE and settling, whether the all-pass makes its linear loop unstable, the all-pass IAE ratio)
    and each mu design of :data:`MU_GRID` (RP peak, IAE, settling, drift). With the former weights
    (W_d = 30) robust performance cost mu its speed; with W_d = 1000 it does not."""
    import itertools

    from .sect4 import _hinf_run, _mu_run
    out = {"hinf": [], "mu": []}
    for key, grid in (("hinf", HINF_GRID), ("mu", MU_GRID)):
        for vals in itertools.product(*grid.values()):
            w = dict(zip(grid, vals))
            t = COURSE_TUNING.with_(**{key: getattr(COURSE_TUNING, key).with_(**w)})
            ctx = FactsContext(params, t)
            row = dict(w)
            try:
                K = getattr(ctx, key)().K
            except ValueError as exc:
                row["error"] = str(exc).splitlines()[0]
                out[key].append(row)
                continue
            run = _hinf_run if key == "hinf" else _mu_run
            m, a = run(ctx), run(ctx, "allpass")
            row |= {"iae": m["iae"], "settling_time": m["settling_time"], "peak_phi": m["peak_phi"],
                    "drift": m["drift"], "allpass_stable": ctx.max_real(K, "allpass") < -1e-6,
                    "allpass_iae_ratio": (a["iae"] / m["iae"]) if (a["iae"] and m["iae"]) else None}
            if key == "hinf":
                row["rolloff"] = ctx.rolloff(K)
            else:
                row["rp_peak"] = ctx.robustness("mu")["RP"]["peak"]
            out[key].append(row)
            if log:
                log(f"{key} {w}: " + ", ".join(f"{k}={v:.3g}" if isinstance(v, float) else f"{k}={v}"
                                               for k, v in row.items() if k not in w))
    return out


def write_profile(path: str, params: PlantParameters, name: str, notes: str | None = None) -> None:
    """Write a rig profile holding every parameter of ``params`` that differs from the course's built-in
    set (which is what a profile's missing parameters keep), ``notes`` as comment lines at the top."""
    from .. import rigs

    head = "".join(f"# {ln}\n" for ln in (notes or "").splitlines())
    text = head + rigs.dumps(params, name, only_changed=True)
    try:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(text)
    except OSError as exc:
        raise rigs.RigError(f"{path}: cannot write ({exc.strerror or exc})") from None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pendcon_course.facts.search", description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--rigs", type=int, default=24, help="stage-1 candidates drawn (besides the starts)")
    ap.add_argument("--top", type=int, default=3, help="candidates retuned in stage 2")
    ap.add_argument("--tunings", type=int, default=10, help="draws per section in stage 2")
    ap.add_argument("--spread", type=float, default=1.3, help="factor around the start values")
    ap.add_argument("--start", action="append", default=None, metavar="FILE",
                    help="a rig profile to start from (repeatable; default: the bundled sets)")
    ap.add_argument("--out", help="write the best rig as a rig profile (TOML) here")
    ap.add_argument("--json", help="write the whole search record (strict JSON) here")
    ap.add_argument("--tradeoff", action="store_true",
                    help="instead of searching, print the Sect. IV weight trade-off on the (first) start rig")
    a = ap.parse_args(argv)
    starts = None
    if a.start:
        from .. import rigs
        from ..dataio import DataError
        starts = {}
        for path in a.start:
            try:
                prof = rigs.load(path)
            except DataError as exc:
                print(f"error: {exc}", file=sys.stderr)
                return 2
            starts[prof.name] = prof.parameters
    if a.tradeoff:
        params = next(iter(starts.values())) if starts else course_parameters()
        rec = tradeoff_sect4(params, log=print)
        if a.json:
            from ..report import write_json
            write_json(a.json, rec)
        return 0
    res = search(a.seed, a.rigs, a.top, a.tunings, starts, a.spread,
                 log=lambda s: print(s, file=sys.stderr, flush=True))
    best = res["best"]
    print(f"best: {best['name']}: {best['facts']['holds']} of {best['facts']['of']} claims hold "
          f"({res['seconds']} s, seed {a.seed})")
    if a.out:
        write_profile(a.out, best["params"], f"paper facts search: {best['name']} (seed {a.seed})",
                      notes=f"found by python -m pendcon_course.facts.search --seed {a.seed} --rigs {a.rigs} "
                            f"--top {a.top} --tunings {a.tunings} --spread {a.spread}")
    if a.json:
        from ..report import write_json
        rec = dict(res)
        rec["best"] = {"name": best["name"], "params": best["params"].as_dict(),
                       "tuning": best["tuning"].as_dict(), "facts": best["facts"]}
        write_json(a.json, rec)
    return 0


if __name__ == "__main__":
    sys.exit(main())
