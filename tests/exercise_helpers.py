"""What every exercise's tests check of its notebooks: the solution passes its one grade cell for a
student id, and the generated student version fails it gracefully with the stub's hint."""
import os

from pendcon_course.exercises.build import ROOT, run_notebook


def assert_solution_passes(nb: str, sid: str) -> None:
    """``solutions/NB`` run as student ``sid``: its one grader reports PASSED."""
    shown = run_notebook(os.path.join(ROOT, "solutions", nb), sid)
    assert len(shown) == 1 and shown[0].passed, shown


def assert_student_version_not_yet(nb: str, sid: str = "alice") -> None:
    """``exercises/NB`` (the stubs) run as ``sid``: NOT YET, naming the stub, and no traceback."""
    shown = run_notebook(os.path.join(ROOT, "exercises", nb), sid)
    assert len(shown) == 1 and not shown[0].passed and "NotImplementedError" in str(shown[0]), shown
