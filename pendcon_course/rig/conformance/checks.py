"""The conformance checks: one per requirement of ``docs/rig-protocol.md``, named by its section,
registered in :data:`CHECKS` in the order they run: the modules below, in the document's order."""
# the order of these imports is the order of the checks
from . import checks_sessions, checks_frames, checks_answers  # noqa: F401, I001
from . import checks_commands, checks_timing, checks_safety  # noqa: F401, I001
from .context import CHECKS, U_MOVE, U_SMALL, Check, CheckFailed, CheckSkipped, Context

__all__ = ["CHECKS", "Check", "CheckFailed", "CheckSkipped", "Context", "U_SMALL", "U_MOVE"]
