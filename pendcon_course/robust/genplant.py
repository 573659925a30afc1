"""The generalized plant of Fig. 4.1, built from named signals with ``control.interconnect``.

Signals (all deviations from up-up)::

    d1 --W_d--> d1w ;  up = u + d1w [+ wD]          (the plant input: control plus disturbance)
    G: up -> (delta, phi) ; y = (delta, phi) + (d_delta, d_phi)     (output disturbance d)
    z1 = W1 y = diag(w1, w1) y ;  z2 = W2 u ;  [zD = W_Delta u]

Inputs, in order: ``[wD,] d_delta, d_phi, d1, u``; outputs: ``[zD,] z1_delta, z1_phi, z2, y_delta,
y_phi``. With the controller u = K y the closed loop from (d, d1) to (z1, z2) is

    z1 = W1 S_o d + W1 S_o G W_d d1 ,     z2 = W2 K S_o d + W2 T_i W_d d1

(the paper writes a minus sign on z2 for u = -K y; the norm does not care). With ``w_delta`` given,
the uncertainty channel of the input multiplicative set G (1 + W_Delta Delta) is added first: the
structure for mu is then ``[(1, 1), (3, 3)]`` (a scalar complex Delta and the performance block).
The uncertainty output is the controller's signal alone, zD = W_Delta u: the all-pass does also see
the disturbance, but that is constant and G_el(0) = 1, so on it the all-pass does exactly nothing;
a constant W_d would otherwise pretend the disturbance were broadband and put W_Delta(inf) W_d
straight into D11.
"""
from __future__ import annotations

import control as ct

from .weights import HinfWeights, DEFAULT_WEIGHTS, w1_tf, w2_tf

__all__ = ["generalized_plant", "design_plant", "PERF_BLOCK", "MU_BLOCKS"]

PERF_BLOCK = (3, 3)
"""(inputs d_delta, d_phi, d1 ; outputs z1_delta, z1_phi, z2) of the performance channel."""
MU_BLOCKS = [(1, 1), PERF_BLOCK]
"""The mu structure of Fig. 4.1 with the uncertainty: scalar complex Delta, then performance."""


def design_plant(resonance=None, params=None) -> ct.StateSpace:
    """The design model: mechanics at up-up, PWM lag and the identified H(s) (the extended plant).

    ``resonance`` defaults to :func:`pendcon_course.extension.identified_resonance`.
    """
    from ..extension import identified_resonance
    from ..parameters import NOMINAL
    from ..plant import Plant
    if resonance is None:
        resonance = identified_resonance()[0]
    G = Plant.extended(params=params or NOMINAL, resonance=resonance).linear("up-up")
    return ct.ss(G.A, G.B, G.C, G.D, inputs=["up"], outputs=["delta", "phi"], name="G",
                 states=list(G.state_labels))


def generalized_plant(weights: HinfWeights = DEFAULT_WEIGHTS, G: ct.StateSpace | None = None,
                      w_delta=None) -> ct.StateSpace:
    """P of Fig. 4.1 (python-control StateSpace with named signals; measurements, controls last).

    Parameters
    ----------
    weights : the w1, W2, W_d parameters.
    G : plant u [V] -> (delta, phi) [rad]; default :func:`design_plant`.
    w_delta : None for the H-infinity design, or the uncertainty weight W_Delta (a SISO LTI) to add
        the input-multiplicative uncertainty channel (wD -> zD) first.
    """
    G = design_plant() if G is None else G
    if G.ninputs != 1 or G.noutputs != 2:
        raise ValueError(f"G must map one input u to (delta, phi); got {G.ninputs} in, {G.noutputs} out")
    G = ct.ss(G.A, G.B, G.C, G.D, inputs=["up"], outputs=["delta", "phi"], name="G")
    w1 = ct.ss(w1_tf(weights))
    W1 = ct.append(w1, w1)
    W1 = ct.ss(W1.A, W1.B, W1.C, W1.D, inputs=["y_delta", "y_phi"], outputs=["z1_delta", "z1_phi"],
               name="W1")
    W2 = ct.ss(w2_tf(weights))
    W2 = ct.ss(W2.A, W2.B, W2.C, W2.D, inputs=["u"], outputs=["z2"], name="W2")
    Wd = ct.ss([], [], [], [[weights.W_d]], inputs=["d1"], outputs=["d1w"], name="Wd")
    sums = [ct.summing_junction(["delta", "d_delta"], "y_delta", name="sum_delta"),
            ct.summing_junction(["phi", "d_phi"], "y_phi", name="sum_phi")]
    systems = [G, W1, W2, Wd] + sums
    inputs = ["d_delta", "d_phi", "d1", "u"]
    outputs = ["z1_delta", "z1_phi", "z2", "y_delta", "y_phi"]
    if w_delta is None:
        systems.append(ct.summing_junction(["u", "d1w"], "up", name="sum_u"))
    else:
        WD = ct.ss(w_delta)
        if WD.ninputs != 1 or WD.noutputs != 1:
            raise ValueError("w_delta must be a SISO weight")
        systems += [ct.summing_junction(["u", "d1w", "wD"], "up", name="sum_u"),
                    ct.ss(WD.A, WD.B, WD.C, WD.D, inputs=["u"], outputs=["zD"], name="WDelta")]
        inputs = ["wD"] + inputs
        outputs = ["zD"] + outputs
    P = ct.interconnect(systems, inplist=inputs, outlist=outputs, inputs=inputs, outputs=outputs,
                        name="P", check_unused=False)
    return ct.ss(P.A, P.B, P.C, P.D, inputs=inputs, outputs=outputs, name="P",
                 states=[f"P_x{i}" for i in range(P.nstates)])
