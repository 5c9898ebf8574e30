# Two entry points on a fresh machine:  `make demo` (quick benchmark, visible result) and `make test`.
# Each bootstraps its own virtual environment in .venv.
VENV ?= .venv
PY := $(VENV)/bin/python
export MUJOCO_GL ?= egl
export MENAGERIE_ROOT ?= $(abspath ../shared/menagerie)
export PYTHONUNBUFFERED := 1

.PHONY: demo test venv clean

$(VENV)/.installed: pyproject.toml constraints.txt
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q torch==2.14.1 torchvision==0.29.1  # a pair whose operators load on this CPU
	$(PY) -m pip install -q -e '.[test,ray]' -c constraints.txt  # ray: the Ray executor's tests; the physics of our results
	touch $@

venv: $(VENV)/.installed

demo: $(VENV)/.installed
	$(VENV)/bin/ssargsim demo --out out/demo

test: $(VENV)/.installed
	$(VENV)/bin/pytest -q --durations=15  # the slowest tests, to keep the suite fast

clean:
	rm -rf $(VENV) out
