# Two commands set everything up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test docs typecheck kernels browser fuzz lint clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test,adcp,ros,ros2,dask,export,report,live,docs]'
	touch $(STAMP)

CPTLOGS := $(VENV)/bin/cptlogs

demo: $(STAMP)
	$(CPTLOGS) ingest data_samples/duck_mission.mcap -o out/duck --force
	$(CPTLOGS) ingest data_samples/sci_mission -o out/sci --force
	$(CPTLOGS) validate out/duck
	$(CPTLOGS) info out/duck
	$(CPTLOGS) declare out/duck
	$(CPTLOGS) declare out/sci --json
	$(CPTLOGS) report out/duck -o out/report.html --force

# The report's browser tests drive Debian's chromium (tests/cptlogs/report/test_replay_browser.py).
BROWSER := /usr/bin/chromium

browser:
	@if [ -x $(BROWSER) ]; then :; \
	elif [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	  (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium) \
	    >/dev/null 2>&1 || echo "browser tests will not run: apt-get could not install chromium"; \
	else echo "browser tests will not run: $(BROWSER) is missing and only root can apt-get install chromium"; fi

# mypy checks the installed package cptlogs (config in pyproject.toml [tool.mypy];
# CONTRIBUTING.md, *Checked types*). mypy names modules after their folders, so it reads
# a tree of links where sim/ and cli/ stand as cptlogs/sim and cptlogs/cli.
MYPY_TREE := build/mypy
MYPY := rm -rf $(MYPY_TREE) && mkdir -p $(MYPY_TREE)/cptlogs \
	&& for f in cptlogs/* sim cli; do ln -s "$$PWD/$$f" $(MYPY_TREE)/cptlogs/; done \
	&& MYPYPATH=$(MYPY_TREE) $(PY) -m mypy -p cptlogs

typecheck: $(STAMP)
	$(MYPY)
# The API reference, from the docstrings (docs/conf.py); every warning is an error.
DOCS_BUILD := $(PY) -m sphinx -b html -E -n -W --keep-going -q docs build/docs

docs: $(STAMP)
	$(DOCS_BUILD)

# The simulator's kernels compiled into numba's cache once (tests/warmkernels.py), not
# by every process of the suite on a fresh clone.
kernels: $(STAMP)
	$(PY) -m tests.warmkernels

# The type check, the docs build and the kernels' compilation take one core each: they
# run side by side.
test: $(STAMP) browser
	$(VENV)/bin/ruff check .
	$(MAKE) --no-print-directory -j3 typecheck docs kernels
	$(PY) -m pytest -n auto --dist worksteal

# The long fuzz profile: thousands of generated and mutated inputs (docs/reliability.md).
fuzz: $(STAMP)
	CPTLOGS_FUZZ=long $(PY) -m pytest tests/fuzz -p no:cacheprovider --tb=line

clean:
	rm -rf $(VENV) out build docs/api
