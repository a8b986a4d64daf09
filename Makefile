# The project's commands. `make test` and `make demo` do all set-up from nothing.
VENV := .venv
PY := $(VENV)/bin/python
SETUP_STAMP := $(VENV)/.setup-stamp
SYSTEM_STAMP := $(VENV)/.system-stamp

.PHONY: setup system test test-all demo bench lint golden clean

setup: $(SETUP_STAMP) $(SYSTEM_STAMP)

$(SYSTEM_STAMP): scripts/setup_system.sh
	bash scripts/setup_system.sh
	@mkdir -p $(VENV) && touch $@

$(SETUP_STAMP): pyproject.toml scripts/setup_python.sh
	bash scripts/setup_python.sh

# Everything CI runs: unit, schema, contract, integration (real Zenoh), sim (SAPIEN) and e2e.
test: setup
	$(PY) -m pytest -m "" -q -p no:cacheprovider

# The quick unit run (no processes, no simulator).
test-unit: setup
	$(PY) -m pytest -q -p no:cacheprovider

demo: setup
	$(PY) -m orchestrator demo

bench: setup
	$(PY) bench/bus.py

lint: setup
	$(PY) -m ruff check .

golden: setup
	$(PY) -m bus_schemas golden --write

clean:
	rm -rf $(VENV) .pytest_cache
