# The two commands of the README. Both create .venv from environment.txt when it is missing or older.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.pendcon-installed
JOBS ?= 2

.PHONY: lab reset-notebook test report bench exercises clean-venv

$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r environment.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps -e .
	touch $(STAMP)

## lab: JupyterLab at the repository root (docs, data, exercises, solutions all reachable) with
# notebook 01 open, on the student's working copy work/ (made on the first run, never overwritten;
# the course's own notebooks are served read-only, see pendcon_course/workcopy.py).
# LAB_ROOT: the tree to serve (the browser test points it at a temporary copy); LAB_ARGS: extra options
# (e.g. --no-browser --port=8899). As root (e.g. in a container) Jupyter needs --allow-root.
LAB_ROOT ?= $(CURDIR)
LAB_ARGS ?=
lab: $(STAMP)
	$(PY) -m pendcon_course.workcopy --root "$(LAB_ROOT)" ensure
	$(VENV)/bin/jupyter lab $(if $(filter 0,$(shell id -u)),--allow-root) \
	  --ServerApp.root_dir="$(LAB_ROOT)" \
	  --ServerApp.contents_manager_class=pendcon_course.workcopy.CourseContentsManager \
	  $(LAB_ARGS) "$(LAB_ROOT)/work/notebooks/01_modeling.ipynb"

## reset-notebook NB=03: put the course's version of one notebook back into work/ (yours goes to work/.backup/)
reset-notebook: $(STAMP)
	@test -n "$(NB)" || { echo "usage: make reset-notebook NB=03   (a notebook's name, stem or unique prefix)" >&2; exit 2; }
	$(PY) -m pendcon_course.workcopy --root "$(LAB_ROOT)" reset "$(NB)"

## test: the whole suite: pytest for the package, its docstring examples, nbval for every notebook, and
# the browser test (tests/test_browser.py: JupyterLab in Debian's chromium; skipped, and said so, when
# /usr/bin/chromium is missing: .ci/run installs it). -rs prints every skip's reason.
test: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest -n $(JOBS) --dist loadgroup -rs --nbval-lax --doctest-modules -p no:cacheprovider tests notebooks solutions pendcon_course

report: $(STAMP)
	$(PY) -m pendcon_course report --out report

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

exercises: $(STAMP)
	$(PY) -m pendcon_course.exercises build

clean-venv:
	rm -rf $(VENV)
