"""PendCon course: robust control of an uncertain inverted double pendulum (pendubot).

The package behind the notebooks: the plant (:mod:`.parameters`, :mod:`.mechanics`,
:mod:`.linearize`, :mod:`.actuator`, :mod:`.plant`), the simulator (:mod:`.simulate`), recorded data
(:mod:`.dataio`), identification and diagnosis (:mod:`.identification`), the designs (:mod:`.designs`),
robust synthesis and analysis (:mod:`.robust`), the rig adapter (:mod:`.rig`) and the headless
report (:mod:`.report`). Conventions, units and file formats: ``docs/reference.md`` (SI throughout).
"""
from .dataio import DataError

__version__ = "0.1.0"
__all__ = ["DataError", "__version__"]
