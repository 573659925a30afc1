# The two commands of the README. Both create .venv from environment.txt when it is missing or older.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.pendcon-installed
JOBS ?= 2

.PHONY: lab test report bench exercises clean-venv

$(STAMP): environment.txt pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check -r environment.txt
	$(PY) -m pip install --quiet --disable-pip-version-check --no-deps -e .
	touch $(STAMP)

## lab: open the course in JupyterLab (notebooks/)
# (as root, e.g. in a container, Jupyter needs --allow-root)
lab: $(STAMP)
	$(VENV)/bin/jupyter lab $(if $(filter 0,$(shell id -u)),--allow-root) notebooks/

## test: the whole suite: pytest for the package, its docstring examples, and nbval for every notebook
test: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest -n $(JOBS) --dist loadgroup --nbval-lax --doctest-modules -p no:cacheprovider tests notebooks solutions pendcon_course

report: $(STAMP)
	$(PY) -m pendcon_course report --out report

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

exercises: $(STAMP)
	$(PY) -m pendcon_course.exercises build

clean-venv:
	rm -rf $(VENV)
