"""Robust control of Sect. IV: H-infinity mixed sensitivity, mu analysis and mu synthesis.

One concept per module:

* :mod:`.lft`          generalized-plant plumbing (partition, lower LFT, frequency responses);
* :mod:`.norms`        the H-infinity norm by a dense frequency sweep (the independent check);
* :mod:`.hinf`         :func:`hinfsyn` on SLICOT SB10AD with a bracketed gamma search;
* :mod:`.mu`           mu upper bound (D-scaling, AB13MD), lower bound (power iteration), sweeps;
* :mod:`.mu_two`       the two-block mu upper bound on a whole frequency grid (golden section);
* :mod:`.dfit`         stable minimum-phase fits of D-scales;
* :mod:`.dk`           :func:`musyn`, D-K iteration;
* :mod:`.reduce`       balanced truncation of (possibly unstable) controllers, factorised once;
* :mod:`.weights`      the paper's w1, W2, W_d;
* :mod:`.uncertainty`  the all-pass G_el and its cover W_Delta;
* :mod:`.genplant`     the generalized plant of Fig. 4.1 from named signals;
* :mod:`.design`       the course's H-infinity and mu controllers (Design objects), mu analysis of any K;
* :mod:`.analysis`     G S_o, T_i, roll-off and disturbance metrics of any controller;
* :mod:`.interactive`  the notebook callbacks; :mod:`.plots` the figures; :mod:`.report_part`;
* :mod:`._threads`     single-threaded BLAS for these small problems (threadpoolctl, optional).
"""
from .hinf import HinfError, hinfsyn, hinf_synthesis
from .mu import mu_upper, mu_lower, worst_perturbation, mu_sweep
from .dk import musyn

__all__ = ["hinfsyn", "hinf_synthesis", "HinfError", "musyn", "mu_upper", "mu_lower",
           "worst_perturbation", "mu_sweep"]
