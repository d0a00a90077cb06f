# pragmata: two entry points. `make demo` runs the main job, `make test` the tests.
# Each creates .venv (or reuses it) and installs what it needs.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

CHROMIUM := /usr/bin/chromium
.PHONY: demo test bench lint typecheck clean chromium

$(BIN)/python:
	@$(PY) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)' || \
	  { echo "pragmata needs Python >= 3.11 (found: $$($(PY) --version))"; exit 1; }
	@command -v java >/dev/null || echo "note: java not found; 'pragmata check' (HermiT) needs it: apt-get install -y default-jre-headless"
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip

# every optional part (the extras of pyproject.toml: simulation, Fast Downward, robots, films, server, OWL) and
# the test tools; a user's own install may take only the core: pip install . (see README.md, Installing)
$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/pip install -q -e '.[all,dev]'
	@touch $(STAMP)

demo: $(STAMP)
	$(BIN)/python scenes/demo.py

# The HTML report is tested in a real headless browser: Debian's chromium, installed only if missing.
chromium:
	@test -x $(CHROMIUM) || { \
	  echo "the report tests need a headless browser: installing Debian's chromium (apt-get install -y chromium)"; \
	  apt-get install -y chromium || { apt-get update && apt-get install -y chromium; } || \
	  { echo "could not install chromium; as root run: apt-get install -y chromium"; exit 1; }; }

# one worker per core (pytest-xdist), each test file on one worker: a file's module fixtures are built once
test: $(STAMP) chromium
	$(BIN)/python -m pytest -q -n auto --dist loadfile

bench: $(STAMP)
	$(BIN)/python bench/kb_bench.py
	$(BIN)/python bench/plan_bench.py
	$(BIN)/python bench/ground_bench.py
	$(BIN)/python bench/scenes_bench.py
	$(BIN)/python bench/server_bench.py
	$(BIN)/python bench/robots_bench.py
	$(BIN)/python bench/cli_bench.py
	$(BIN)/python bench/faults_bench.py
	$(BIN)/python bench/learning_bench.py
	$(BIN)/python bench/tamp_bench.py

lint: $(STAMP)
	$(BIN)/pragmata lint

typecheck: $(STAMP)
	$(BIN)/python -m mypy kb reasoner grounding

clean:
	rm -rf $(VENV) build *.egg-info
