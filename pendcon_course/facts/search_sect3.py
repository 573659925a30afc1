"""A seeded search for a lab rig on which every Sect. III claim (III.1-III.8) holds.

Sect. III of the paper makes eight checkable claims (:mod:`pendcon_course.facts.sect3`). On the former
course rig (profile ``former_course``) III.5 fails (the stable large-r LQ survives 6 V); on the
strong-motor variant III.3 (Fig. 3.1) fails; on the short-link candidate III.6 (the H2 settles) fails.
This module asks, reproducibly from a seed, whether *any* rig a lab would build has all eight, and if
not, which claims exclude each other. Its run ``--seed 1 --bundled former_course`` found the rig the
course now uses (draw 3; :data:`pendcon_course.parameters.COURSE`, with the LQ settings it found, r =
1e-2 and gamma = 0.3, as the course's LQ defaults).

What is drawn (:func:`draw_rig`): around a start rig (the course's by default, or any rig profile), each
of the mechanical parameters m1, l1, J1S, L, m2, l2, J2S, the D1 Coulomb friction r_phi_c and the motor's
torque constant c_a is scaled log-uniformly within ``spread`` of its start value (c_a optionally from a
range of its own), and a draw is kept only inside :data:`BOUNDS` and :func:`plausible`. The bounds are
those of a table-top pendubot built in a teaching lab: aluminium links of 0.1-0.4 m (D1 to D2) and up
to about 0.6 m in total, link masses 0.05-1.5 kg (a rod and a T-piece with a bearing and an encoder),
inertias no smaller than about a thin rod's, and a small direct-drive DC motor of 0.05-0.5 N m/A
behind the course's 0.5 A/V current amplifier (the +-10 V limit is 5 A: 0.25-2.5 N m). The 6 V
disturbance, the +-10 V limit, the PWM lag and the IdHFDyn stay the paper's. ``omega2`` keeps only
rigs whose upper-mode frequency omega_2 lies in a band (e.g. the 7-9.3 rad/s of the earlier passes). A start
rig outside the ranges is refused (the draws around it would be too).

What is retuned per rig (:class:`Sect3Settings`): the Sect. III settings a designer may choose, within
what the paper's words allow. The "large" r of the LQ and its H2 (:data:`R_GRID`, in course-motor terms,
made torque-equivalent on each rig's motor as ``facts`` does; "large" is itself checked, by III.4); the
LQ differentiator ratio gamma (:data:`GAMMA_GRID`; the paper: "a suitable number gamma < 1"); and the
H2's sigma_w (:data:`SIGMA_W_GRID`; the paper: "the only design parameter for the Kalman filter ... a
reasonable compromise has to be found by trial and error"), strictly between the two ends that III.8
fixes (1e-10 and 1e-5 N^2 m^2 s). Nothing else: lambda and gamma of the pole placements (III.1-III.3)
are the paper's own numbers, q_e is the course's 0.5.

How a rig is checked (:func:`check_rig`): with the claims' own check functions of
:mod:`pendcon_course.facts.sect3` on a :class:`Sect3Context` (a :class:`FactsContext` whose LQ/H2 pair
is the one (r, gamma, sigma_w) being tried), so the search and ``facts`` cannot disagree; cheapest
claims first (III.1: two eigenvalue sets; III.2: one 5 s run; III.3: the Fig. 3.1 grid, simulated in
order of the smallest unstable pole and stopped at the first setting that shows it (:func:`fig_3_1_holds`,
the same verdict as the claim's full scan); then per r: III.4, III.8, a gamma with III.5, a sigma_w with
III.6 and III.7), and with ``early_exit`` the rig is given up at its first failed claim. A rig that has
all eight with some settings is checked once more with ``facts``' own :func:`check_all` and the course's
settings (what ``python -m pendcon_course facts --rig FILE`` shows).

Run (single process; ``--minutes`` bounds a run)::

    nice -n 15 python -m pendcon_course.facts.search_sect3 --seed 1 --rigs 400 --minutes 12 \\
        --bundled former_course --json sect3_search.json --out found.toml

Conventions as everywhere in the course: u = K y, y = (delta, phi - pi) [rad], u [V]; phi from the
hanging position (pi = upright), delta = psi - phi.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections import Counter
from dataclasses import dataclass

import numpy as np

from ..designs.h2 import H2_DEFAULTS
from ..designs.lq import LQ_DEFAULTS
from ..designs.motor_strength import GAMMA_GRID as PP_GAMMAS
from ..designs.motor_strength import LAMBDA_GRID as PP_LAMBDAS
from ..designs.motor_strength import fig_3_1_scan, fig_3_1_settings
from ..linearize import pole_zero_structure
from ..parameters import PlantParameters
from . import check, check_all
from .context import COURSE_TUNING, FactsContext, course_parameters
from .registry import CLAIMS
from .sect3 import SIGMA_W_LARGE, SIGMA_W_SMALL

__all__ = ["SECT3", "BOUNDS", "DRAWN", "R_GRID", "GAMMA_GRID", "SIGMA_W_GRID", "Sect3Settings",
           "COURSE_SETTINGS", "PAIR_ORDER", "Sect3Context", "plausible", "draw_rig", "fig_3_1_holds",
           "check_rig", "facts_verdict", "search", "summarize", "main"]

SECT3 = tuple(c.id for c in CLAIMS if c.id.startswith("III."))
"""The Sect. III claim ids, III.1 ... III.8."""
_CLAIM = {c.id: c for c in CLAIMS}

DRAWN = ("m1", "l1", "J1S", "L", "m2", "l2", "J2S", "r_phi_c", "c_a")
"""The parameters drawn (the mechanics, the D1 Coulomb friction and the motor's torque constant)."""
BOUNDS = {"m1": (0.2, 1.5), "l1": (0.02, 0.25), "J1S": (5e-4, 3e-2), "L": (0.10, 0.40),
          "m2": (0.05, 0.50), "l2": (0.05, 0.30), "J2S": (1e-4, 2e-2), "r_phi_c": (0.002, 0.04),
          "c_a": (0.05, 0.50)}
"""Lab ranges [SI: kg, m, kg m^2, N m, N m/A] of the drawn parameters (module docstring: why)."""
R_GRID = (3e-1, 1e-1, 3e-2, 1e-2, 1e-3)
"""The "large" r values [m^2/V^2] tried, in course-motor terms (scaled by (k / k_course)^2 on a rig);
largest first (the softest LQ, the likeliest to fall), down to the course's 1e-3."""
GAMMA_GRID = (0.1, 0.15, 0.2, 0.3)
"""LQ differentiator ratios gamma = T_0 / T_D [-] tried (the course's 0.1 first)."""
SIGMA_W_GRID = (3e-8, 1e-8, 1e-7, 3e-9, 3e-7, 1e-6)
"""H2 plant-noise densities sigma_w [N^2 m^2 s] tried (the course's 3e-8 first), inside III.8's ends."""
assert all(SIGMA_W_SMALL < s < SIGMA_W_LARGE for s in SIGMA_W_GRID)


@dataclass(frozen=True)
class Sect3Settings:
    """One choice of the Sect. III settings: the LQ/H2 pair's r (course-motor terms) [m^2/V^2], the
    LQ differentiator ratio gamma [-] and the H2's sigma_w [N^2 m^2 s]."""

    r_base: float
    lq_gamma: float
    sigma_w: float

    def as_dict(self) -> dict:
        return {"r_base": self.r_base, "lq_gamma": self.lq_gamma, "sigma_w": self.sigma_w}


COURSE_SETTINGS = Sect3Settings(LQ_DEFAULTS["r"], LQ_DEFAULTS["gamma"], H2_DEFAULTS["sigma_w"])
"""The course's own Sect. III settings (r = 1e-2, gamma = 0.3, sigma_w = 3e-8; until 2026-12-16 r = 1e-3,
gamma = 0.1)."""


@dataclass
class Sect3Context(FactsContext):
    """A :class:`FactsContext` whose large-r LQ/H2 pair is one :class:`Sect3Settings` (:meth:`use`).

    The claims of :mod:`.sect3` run unchanged on it: the pair they pick is the one (r, gamma) of the
    settings and the H2 has the settings' sigma_w. Designs and runs that do not depend on the settings
    (the pole placements, the Fig. 3.1 scan, the LQ of a given (r, gamma)) stay cached across
    :meth:`use`; the H2 runs and the pair are cached per sigma_w and per settings.
    """

    sigma_w: float = H2_DEFAULTS["sigma_w"]

    def use(self, s: Sect3Settings) -> "Sect3Context":
        """Make ``s`` the settings the claims see; returns self."""
        self.tuning = self.tuning.with_(lq_r=(s.r_base,), lq_gammas=(s.lq_gamma,))
        self.sigma_w = s.sigma_w
        return self

    def h2(self, r_base: float = LQ_DEFAULTS["r"], sigma_w: float | None = None):
        return super().h2(r_base, self.sigma_w if sigma_w is None else sigma_w)

    def memo(self, key, fn):
        if key == "lq_h2_pair":
            key = (key, self.tuning.lq_r, self.tuning.lq_gammas, self.sigma_w)
        elif (isinstance(key, tuple) and len(key) > 1 and key[0] == "dist" and isinstance(key[1], tuple)
              and key[1][:1] == ("h2",)):
            key = key + ("sigma_w", self.sigma_w)
        return super().memo(key, fn)


# ----- drawing rigs -----
def _logu(rng, lo, hi):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def plausible(p: PlantParameters) -> bool:
    """A rig a lab would build: every drawn parameter inside :data:`BOUNDS`, S1 inside the lower link
    (l1 < L), J2S at least 0.3 x a thin rod's of length 2 l2 and J1S at least 0.3 x a thin rod's of
    length 2 l1 (a link's inertia about its centre of gravity cannot be much below a rod's)."""
    inside = all(BOUNDS[n][0] <= getattr(p, n) <= BOUNDS[n][1] for n in DRAWN)
    rod2 = p.m2 * (2 * p.l2) ** 2 / 12
    rod1 = p.m1 * (2 * p.l1) ** 2 / 12
    return bool(inside and p.l1 < p.L and p.J2S >= 0.3 * rod2 and p.J1S >= 0.3 * rod1)


def draw_rig(rng, start: PlantParameters, spread: float = 1.3, c_a: tuple | None = None,
             omega2: tuple | None = None, tries: int = 2000) -> PlantParameters:
    """One candidate around ``start`` (module docstring): each of :data:`DRAWN` x a log-uniform factor in
    [1/spread, spread] (c_a log-uniform in the range ``c_a`` [N m/A] when given), kept if
    :func:`plausible` and, with ``omega2`` = (lo, hi) [rad/s], if omega_2 lies in it."""
    for _ in range(tries):
        ch = {n: getattr(start, n) * _logu(rng, 1 / spread, spread) for n in DRAWN}
        if c_a is not None:
            ch["c_a"] = _logu(rng, *c_a)
        p = start.with_(**{k: float(f"{v:.5g}") for k, v in ch.items()})
        if not plausible(p):
            continue
        if omega2 is not None and not omega2[0] <= pole_zero_structure(p).omega_2 <= omega2[1]:
            continue
        return p
    raise RuntimeError(f"no plausible rig drawn in {tries} tries: spread, c_a or omega2 range too narrow "
                       "for the start rig")


# ----- checking one rig -----
def fig_3_1_holds(ctx: FactsContext) -> tuple[bool, dict]:
    """III.3's verdict with an early exit: the pole placements of the claim's grid that are linearly
    unstable with the IdHFDyn are simulated (each by ``fig_3_1_scan`` itself, on a one-point grid) in
    order of their largest real pole, smallest first, until one stays up with u at its limits.
    Holds exactly when the claim's full scan has a setting that shows Fig. 3.1."""
    unstable = []
    for g in PP_GAMMAS:
        for lam in PP_LAMBDAS:
            try:
                K = ctx.pole_placement(lam, g).K
            except ValueError:
                continue
            m = ctx.max_real(K, "extended")
            if m >= 0:                      # fig_3_1_scan's own test (worst < 0 is skipped)
                unstable.append((m, lam, g))
    unstable.sort()
    for n, (m, lam, g) in enumerate(unstable, 1):
        good = fig_3_1_settings(fig_3_1_scan(ctx.params, (lam,), (g,)))
        if good:
            return True, {"unstable_settings": len(unstable), "simulated": n,
                          "example": {k: good[0][k] for k in ("lambda", "gamma", "max_real_pole",
                                                              "share_at_limit")}}
    return False, {"unstable_settings": len(unstable), "simulated": len(unstable)}


def _verdict(ctx, cid) -> tuple[bool, dict]:
    try:
        f = check(_CLAIM[cid], ctx)
    except Exception as exc:  # noqa: BLE001 - a pair that cannot be formed fails the claim
        return False, {"error": f"{type(exc).__name__}: {exc}"}
    return f.holds, f.numbers


def _mechanism(p: PlantParameters) -> dict:
    pz = pole_zero_structure(p)
    return {"omega_1": pz.omega_1, "omega_2": pz.omega_2, "kd_over_a1": p.k * p.d_step / p.a1,
            "k_umax_over_a1": p.k * p.u_limit / p.a1}


PAIR_ORDER = ("III.4", "III.8", "III.5", "III.6", "III.7")
"""The order in which the pair's claims are checked for one r (cheapest and most decisive first)."""


def _pair_row(ctx: Sect3Context, r, early_exit: bool, gammas, sigmas) -> dict:
    """One r: III.4, III.8, a gamma with III.5, then a sigma_w with both III.6 and III.7."""
    row = {"r_base": r, "holds": [], "fails": []}

    def note(cid, ok):
        (row["holds"] if ok else row["fails"]).append(cid)
        return ok
    go = lambda: not early_exit or not row["fails"]  # noqa: E731 - go on after a failure only without early exit
    ctx.use(Sect3Settings(r, gammas[0], sigmas[0]))
    note("III.4", _verdict(ctx, "III.4")[0])
    if go():
        note("III.8", _verdict(ctx, "III.8")[0])
    g_ok = None
    if go():
        row["lq"] = []
        for g in gammas:
            ctx.use(Sect3Settings(r, g, sigmas[0]))
            ok, num = _verdict(ctx, "III.5")
            row["lq"].append({"lq_gamma": g, "falls": ok, "stable": num.get("lq_stable_extended"),
                              "peak_phi": num.get("peak_phi"), "fell_at": num.get("fell_at")})
            if ok:
                g_ok = g
                break
        note("III.5", g_ok is not None)
    if go():
        g_use = gammas[0] if g_ok is None else g_ok
        row["h2"], hit6, hit7 = [], False, False
        for s in sigmas:
            ctx.use(Sect3Settings(r, g_use, s))
            ok6, n6 = _verdict(ctx, "III.6")
            ok7, _ = _verdict(ctx, "III.7")
            row["h2"].append({"sigma_w": s, "III.6": ok6, "III.7": ok7, "survives": n6.get("survives"),
                              "peak_phi": n6.get("peak_phi"), "settling_time": n6.get("settling_time")})
            hit6, hit7 = hit6 or ok6, hit7 or ok7
            if ok6 and ok7:
                if not row["fails"]:
                    row["settings"] = Sect3Settings(r, g_use, s).as_dict()
                break
        note("III.6", hit6)
        note("III.7", hit7)
    return row


def _pair_search(ctx: Sect3Context, early_exit: bool, rs, gammas, sigmas) -> dict:
    """:func:`_pair_row` for each r until one has all five claims. Returns ``rows`` and ``best``: that
    r, else the r with the most of them holding (ties: the one that failed latest in
    :data:`PAIR_ORDER`), and ``some_r``: the claims that hold with at least one r."""
    rows = []
    for r in rs:
        rows.append(_pair_row(ctx, r, early_exit, gammas, sigmas))
        if "settings" in rows[-1]:
            break
    best = max(rows, key=lambda w: (len(w["holds"]), PAIR_ORDER.index(w["fails"][0]) if w["fails"] else 9))
    some = sorted({c for w in rows for c in w["holds"]}, key=PAIR_ORDER.index)
    return {"rows": rows, "best": best, "some_r": some}


def check_rig(params: PlantParameters, early_exit: bool = True, rs=R_GRID, gammas=GAMMA_GRID,
              sigmas=SIGMA_W_GRID) -> dict:
    """Sect. III on one rig with the settings retuned (module docstring). Returns (JSON-able):
    ``all`` (every claim holds with the ``settings`` found), ``holds`` / ``fails`` (ids checked;
    with ``early_exit`` the checking stops at the first failed claim, and ``first_fail`` names it),
    the per-claim numbers of III.1-III.3, ``pair`` (one row per r tried, the ``best`` and the claims that
    hold with ``some_r``), ``mechanism`` (omega_1, omega_2
    [rad/s], k d / a1 and k u_max / a1 [-]) and ``seconds``."""
    t0 = time.perf_counter()
    ctx = Sect3Context(params)
    rec = {"mechanism": _mechanism(params), "holds": [], "fails": [], "first_fail": None, "numbers": {}}
    done = False
    for cid in ("III.1", "III.2", "III.3"):
        ok, num = fig_3_1_holds(ctx) if cid == "III.3" else _verdict(ctx, cid)
        rec["numbers"][cid] = num
        rec["holds" if ok else "fails"].append(cid)
        if not ok and rec["first_fail"] is None:
            rec["first_fail"] = cid
            if early_exit:
                done = True
                break
    if not done:
        pair = _pair_search(ctx, early_exit, rs, gammas, sigmas)
        rec["pair"] = pair
        rec["holds"] += pair["best"]["holds"]
        rec["fails"] += pair["best"]["fails"]
        if rec["first_fail"] is None and pair["best"]["fails"]:
            rec["first_fail"] = pair["best"]["fails"][0]
    rec["all"] = not rec["fails"] and len(rec["holds"]) == len(SECT3)
    rec["settings"] = rec["pair"]["best"].get("settings") if rec["all"] else None
    rec["seconds"] = round(time.perf_counter() - t0, 2)
    return rec


def facts_verdict(params: PlantParameters, settings: dict | None = None) -> dict:
    """What ``facts --rig`` shows for Sect. III on ``params``: ``check_all`` with the course's settings
    (``course``) and, given a rig's found ``settings``, with the course's lists of r and gamma extended
    by the found r and gamma (``extended``: what ``facts`` would show if its Tuning tried them too;
    sigma_w stays the course's, ``facts`` has no setting for it)."""
    def run(tuning):
        fs = check_all(params, tuning, ids=SECT3)
        return {"holds": [f.id for f in fs if f.holds], "fails": [f.id for f in fs if not f.holds]}
    out = {"course": run(COURSE_TUNING)}
    if settings is not None:
        t = COURSE_TUNING
        lq_r = t.lq_r + ((settings["r_base"],) if settings["r_base"] not in t.lq_r else ())
        gam = t.lq_gammas + ((settings["lq_gamma"],) if settings["lq_gamma"] not in t.lq_gammas else ())
        out["extended"] = run(t.with_(lq_r=lq_r, lq_gammas=gam)) | {"lq_r": list(lq_r), "lq_gammas": list(gam)}
    return out


# ----- the search -----
def search(seed: int = 0, rigs: int = 100, starts=None, spread: float = 1.3, c_a=None, omega2=None,
           early_exit: bool = True, minutes: float | None = None, log=None) -> dict:
    """Check the start rigs, then ``rigs`` draws (cycling through the starts) from
    ``numpy.random.default_rng(seed)``, stopping early after ``minutes``. Returns the JSON-able record:
    every rig's parameters (the drawn ones) and :func:`check_rig` record, and :func:`summarize`."""
    rng = np.random.default_rng(seed)
    starts = {"course": course_parameters()} if starts is None else dict(starts)
    names = list(starts)
    t0 = time.perf_counter()
    out = []

    def run(name, p):
        rec = check_rig(p, early_exit)
        if rec["all"]:
            rec["facts"] = facts_verdict(p, rec["settings"])
        out.append({"name": name, "params": {n: getattr(p, n) for n in DRAWN}, **rec})
        if log:
            m = rec["mechanism"]
            log(f"{name}: {'ALL of Sect. III' if rec['all'] else 'fails ' + ','.join(rec['fails'])} "
                f"(omega_2 {m['omega_2']:.2f} rad/s, kd/a1 {m['kd_over_a1']:.2f}, {rec['seconds']:.1f} s)")

    if rigs:
        for name, p in starts.items():
            out_of = [f"{n} = {getattr(p, n):g} (lab range {BOUNDS[n][0]:g}..{BOUNDS[n][1]:g})" for n in DRAWN
                      if not BOUNDS[n][0] <= getattr(p, n) <= BOUNDS[n][1]]
            if out_of:
                raise RuntimeError(f"start rig {name!r} lies outside the search's lab ranges: {'; '.join(out_of)}")
    for name, p in starts.items():
        run(name, p)
    stopped = None
    for i in range(rigs):
        if minutes is not None and time.perf_counter() - t0 > 60 * minutes:
            stopped = f"time limit {minutes:g} min after {i} draws"
            break
        sname = names[i % len(names)]
        run(f"draw{i}<{sname}", draw_rig(rng, starts[sname], spread, c_a, omega2))
    return {"seed": seed, "rigs_asked": rigs, "spread": spread, "c_a": list(c_a) if c_a else None,
            "omega2": list(omega2) if omega2 else None, "early_exit": early_exit, "starts": names,
            "stopped": stopped, "seconds": round(time.perf_counter() - t0, 1), "rigs": out,
            "summary": summarize(out)}


def summarize(records) -> dict:
    """Counts over :func:`search`'s records: rigs, passes, how often each claim fails, the first
    failed claim (early exit) and the failing sets, and the mechanism ranges of the rigs that have
    III.3 resp. III.5 resp. III.6."""
    n = len(records)
    fails = Counter(c for r in records for c in r["fails"])
    first = Counter(r["first_fail"] for r in records if r["first_fail"])
    sets = Counter(",".join(r["fails"]) for r in records if r["fails"])

    def rng_of(key, cid):
        v = [r["mechanism"][key] for r in records if cid in r["holds"]]
        return [min(v), max(v)] if v else None
    ranges = {cid: {k: rng_of(k, cid) for k in ("omega_2", "kd_over_a1")} for cid in ("III.3", "III.5", "III.6")}
    both = [r["name"] for r in records if {"III.3", "III.5"} <= set(r["holds"])]
    passes = [r for r in records if r["all"]]
    settings = Counter(json.dumps(r["settings"], sort_keys=True) for r in passes)
    return {"rigs": n, "all_of_sect3": [r["name"] for r in passes],
            "pass_settings": dict(settings.most_common()),
            "all_with_course_settings": [r["name"] for r in passes if not r["facts"]["course"]["fails"]],
            "all_with_extended_lists": [r["name"] for r in passes if not r["facts"]["extended"]["fails"]],
            "fails": dict(fails), "first_fail": dict(first), "failing_sets": dict(sets.most_common()),
            "holding_ranges": ranges, "III.3_and_III.5": both}


def _pair_arg(text, name):
    try:
        lo, hi = (float(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{name} wants LO,HI (two numbers), got {text!r}") from None
    if not 0 < lo < hi:
        raise argparse.ArgumentTypeError(f"{name} wants 0 < LO < HI, got {text!r}")
    return lo, hi


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m pendcon_course.facts.search_sect3",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=0, help="seed of numpy.random.default_rng (default 0)")
    ap.add_argument("--rigs", type=int, default=100, help="rigs drawn besides the starts (default 100)")
    ap.add_argument("--minutes", type=float, default=None, help="stop drawing after this many minutes")
    ap.add_argument("--start", action="append", default=None, metavar="FILE",
                    help="a rig profile to start from (repeatable; default: the course's rig)")
    ap.add_argument("--bundled", action="append", default=None, metavar="NAME",
                    help="a bundled rig profile to start from (course, strong_motor, short_link, ...)")
    ap.add_argument("--spread", type=float, default=1.3, help="factor around the start values (default 1.3)")
    ap.add_argument("--c-a", type=lambda s: _pair_arg(s, "--c-a"), default=None, metavar="LO,HI",
                    help="draw the torque constant c_a [N m/A] log-uniform in LO..HI instead")
    ap.add_argument("--omega2", type=lambda s: _pair_arg(s, "--omega2"), default=None, metavar="LO,HI",
                    help="keep only rigs with omega_2 [rad/s] in LO..HI")
    ap.add_argument("--full", action="store_true",
                    help="check every claim on every rig (no early exit): slower, but the failing sets are complete")
    ap.add_argument("--json", help="write the whole search record (strict JSON) here")
    ap.add_argument("--out", help="write a rig with all of Sect. III as a rig profile (TOML) here: of those "
                                  "found, the one with the most claims holding under facts' own settings")
    a = ap.parse_args(argv)
    if a.spread <= 1.0 or a.rigs < 0:
        ap.error("--spread must be > 1 and --rigs >= 0")
    from .. import rigs
    from ..dataio import DataError
    starts = {}
    try:
        for name in a.bundled or ():
            prof = rigs.bundled(name)
            starts[name] = prof.parameters
        for path in a.start or ():
            prof = rigs.load(path)
            starts[prof.name] = prof.parameters
    except DataError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        res = search(a.seed, a.rigs, starts or None, a.spread, a.c_a, a.omega2, not a.full, a.minutes,
                     log=lambda s: print(s, file=sys.stderr, flush=True))
    except RuntimeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    s = res["summary"]
    print(f"{s['rigs']} rigs in {res['seconds']} s (seed {a.seed}); all of Sect. III on "
          f"{len(s['all_of_sect3'])}: {', '.join(s['all_of_sect3']) or 'none'}")
    print(f"claims failing (rigs): {dict(sorted(s['fails'].items()))}")
    print(f"first failed claim: {dict(sorted(s['first_fail'].items()))}")
    for cid, rg in s["holding_ranges"].items():
        print(f"{cid} holds on omega_2 {rg['omega_2']}, kd/a1 {rg['kd_over_a1']}")
    print(f"all of Sect. III with the course's settings (facts --rig): "
          f"{', '.join(s['all_with_course_settings']) or 'none'}; with r and gamma added to facts' lists: "
          f"{', '.join(s['all_with_extended_lists']) or 'none'}")
    if a.out and s["all_of_sect3"]:
        from .search import write_profile
        passes = [r for r in res["rigs"] if r["all"]]
        rec = max(passes, key=lambda r: (len(r["facts"]["course"]["holds"]), len(r["facts"]["extended"]["holds"])))
        p = course_parameters().with_(**rec["params"])
        fv = rec["facts"]["course"]
        write_profile(a.out, p, f"Sect. III search: {rec['name']} (seed {a.seed})", notes=(
            f"Found by python -m pendcon_course.facts.search_sect3 "
            f"{' '.join(argv if argv is not None else sys.argv[1:])}\n"
            f"All of III.1-III.8 hold with the Sect. III settings {rec['settings']};\n"
            f"with the course's settings (facts --rig) {len(fv['holds'])} of 8 hold (failing: "
            f"{', '.join(fv['fails']) or 'none'}).\nSect. IV-V are not tuned on this rig."))
        print(f"wrote {a.out}")
    if a.json:
        from ..report import write_json
        write_json(a.json, res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
