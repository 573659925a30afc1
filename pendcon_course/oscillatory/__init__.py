"""Sect. V of the paper: rejection of the oscillatory disturbance of the mass on the spring.

The controllers are designed on the ``bar`` configuration (both masses fixed on the horizontal bar)
and meet the ``spring`` configuration (one mass on its spring, state ``z``). One concept per module:

* :mod:`.plants`      the design plant (bar) and the plant met (spring), the coupling of Sect. V;
* :mod:`.notch`       the notch-like dynamic weight W_d and the generalized plant with it;
* :mod:`.designs`     ``pole_placement_bar``, ``h2_bar``, ``hinf_bar``, ``hinf_notch``;
* :mod:`.criteria`    the paper's three criteria, linear (poles) and nonlinear (deflection run);
* :mod:`.figures`     Fig. 5.1-5.3;
* :mod:`.interactive` the notebook's notch-weight slider callback;
* :mod:`.recordings`  the reference-rig logs ``data/closed_loop_spring_*.csv``;
* :mod:`.report_part` the report's Sect. V part.
"""
from .plants import bar_plant, spring_plant, spring_frequency, coupling_equations
from .notch import notch_weight, notch_peak, notch_generalized_plant
from .designs import (pole_placement_bar, h2_bar, hinf_bar, hinf_notch, sect5_designs, BAR_WEIGHTS,
                      NOTCH_DEFAULTS, NOTCH_WEIGHTS)
from .criteria import (criteria, spring_mode, pendulum_pole_shift, deflection_run,
                       oscillation_amplitude, decay_rate)

__all__ = ["bar_plant", "spring_plant", "spring_frequency", "coupling_equations", "notch_weight",
           "notch_peak", "notch_generalized_plant", "pole_placement_bar", "h2_bar", "hinf_bar",
           "hinf_notch", "sect5_designs", "BAR_WEIGHTS", "NOTCH_DEFAULTS", "NOTCH_WEIGHTS", "criteria",
           "spring_mode", "pendulum_pole_shift", "deflection_run", "oscillation_amplitude",
           "decay_rate"]
