"""The Sect. III designs: pole placement, LQ and H2 (LQ + Kalman filter).

Every design returns a :class:`pendcon_course.controller.Design` whose ``K`` is a continuous
python-control StateSpace with u = K y, y = (delta, phi - pi) [rad], u [V] (CONTRACT), designed on the
frictionless linearised mechanics at up-up of ``config`` (``"double"`` or ``"bar"``).
"""
from .pole_placement import pole_placement, requested_poles
from .lq import lq, lq_gain, LQ_DEFAULTS
from .h2 import h2, kalman_gain, H2_DEFAULTS, sensor_noise_density

__all__ = ["pole_placement", "requested_poles", "lq", "lq_gain", "LQ_DEFAULTS", "h2", "kalman_gain",
           "H2_DEFAULTS", "sensor_noise_density"]
