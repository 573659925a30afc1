"""Rig profiles: one TOML file per physical rig, so the whole course can move onto another pendulum.

A profile names the rig, says whether ``u`` is an amplifier voltage or a torque, and overrides any of
the course's physical parameters (:class:`pendcon_course.parameters.PlantParameters`; every name that
``python -m pendcon_course rig show`` lists). Parameters it does not give keep the course's values::

    pendcon-rig = 1
    name = "FH Luebeck PendCon"
    input = "voltage"            # or "torque": u is the torque at D1 [N m], no amplifier, no PWM lag
    [parameters]                 # SI units
    m1 = 0.60
    L = 0.25

Which profile is *active*: the file given by ``--rig FILE`` on any command, else the file named by the
environment variable ``PENDCON_RIG``, else the course's own rig (``rigs/course.toml``, which changes
nothing). :data:`pendcon_course.parameters.NOMINAL` is the active profile's parameter set, resolved
when the package is first imported, so one variable moves every command and notebook onto another rig.
Compare rigs inside one program by passing ``profile.parameters`` explicitly.

A profile that cannot be used (unknown key, wrong type, missing ``pendcon-rig``, a negative or
non-finite mass, length, inertia or friction coefficient, an unknown ``input``) raises
:class:`RigError`, a :class:`~pendcon_course.dataio.DataError` whose message is one line naming the
file; the command line turns it into exit status 2.

Examples
--------
>>> from pendcon_course import rigs
>>> rigs.bundled("strong_motor").parameters.c_a
0.25
>>> p = rigs.loads('pendcon-rig = 1\\nname = "x"\\n[parameters]\\nm1 = -1.0\\n', "x.toml")
Traceback (most recent call last):
...
pendcon_course.rigs.RigError: x.toml: parameter 'm1' = -1.0 kg: a mass must be finite and >= 0
"""
from .profile import (BUNDLED, ENV, FORMAT, RigError, RigProfile, active, active_path, bundled, course,
                      course_rig_error, dumps, load, loads, save, show)

__all__ = ["RigError", "RigProfile", "load", "loads", "active", "active_path", "course", "bundled",
           "course_rig_error",
           "BUNDLED", "dumps", "save", "show", "ENV", "FORMAT"]
