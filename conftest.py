"""Root pytest configuration: keep every notebook's cells in one worker (nbval runs a notebook in
one kernel, cell after cell), while the package tests spread over both cores (``--dist loadgroup``)."""
import pytest


def pytest_collection_modifyitems(items):
    for item in items:
        if item.path.suffix == ".ipynb":
            item.add_marker(pytest.mark.xdist_group(item.path.name))
