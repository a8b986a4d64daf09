# The project's commands. `make test` and `make demo` do all set-up from nothing.
VENV := .venv
PY := $(VENV)/bin/python
SETUP_STAMP := $(VENV)/.setup-stamp
SYSTEM_STAMP := $(VENV)/.system-stamp

.PHONY: setup test test-unit demo bench lint golden clean

# The last line compiles the controller solver's numba kernel when its source changed (~30 s;
# cached beside it, then ~1 s), so that no component compiles it while the system starts.
setup: $(SETUP_STAMP) $(SYSTEM_STAMP)
	@$(PY) -c 'import components.controller.hqp_closed_form'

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

# The main job: the whole system deburrs every hole of the default scenario in simulation.
demo: setup
	$(PY) -m orchestrator launch scenarios/deburring.toml

bench: setup
	$(PY) bench/bus.py
	$(PY) bench/controller.py
	$(PY) bench/controller_humanoid.py
	$(PY) bench/vision.py
	$(PY) bench/sim.py
	$(PY) bench/talos_sim.py
	$(PY) bench/plan.py
	$(PY) bench/balance.py
	$(PY) bench/plan_box_flip.py
	$(PY) bench/replay.py

# ruff, then pyright (strict on bus_schemas/ and components/runtime/, basic elsewhere; see
# [tool.pyright] in pyproject.toml). The variable skips pyright's check for a newer release.
lint: setup
	$(PY) -m ruff check .
	PYRIGHT_PYTHON_IGNORE_WARNINGS=1 $(VENV)/bin/pyright -p .

# Regenerates the golden samples (message bytes and small recordings): explicit, reviewed, never in CI.
golden: setup
	$(PY) -m bus_schemas golden --write
	$(PY) scripts/make_golden_recordings.py

clean:
	rm -rf $(VENV) .pytest_cache
