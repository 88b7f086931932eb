# Set-up, tests, demo and benchmarks. Every target creates the virtualenv first when needed.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
DEMO   := demo-output

.PHONY: setup test demo bench lint clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	@if [ "$$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1 && \
	   ! { ldconfig -p | grep -q 'libEGL.so.1' && ldconfig -p | grep -q 'libGL.so.1' && \
	       ldconfig -p | grep -q 'libusb-1.0.so.0' && test -x /usr/bin/chromium; }; then \
		echo "installing the Debian libraries open3d needs (libegl1 libgl1 libusb-1.0-0)" \
		     "and chromium for the viewer's browser test"; \
		apt-get update -q && apt-get install -y -q --no-install-recommends \
			libegl1 libgl1 libusb-1.0-0 chromium; \
	fi
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[all]'
	$(BIN)/eace solvers --compile
	@touch $(STAMP)

test: lint
	$(BIN)/python -m pytest -q

# Style, layering (import-linter contracts in pyproject.toml: no cycles, layers) and types.
lint: setup
	$(BIN)/ruff check eace_opt tests benchmarks
	$(BIN)/ruff format --check eace_opt tests benchmarks
	$(BIN)/lint-imports
	$(BIN)/mypy

demo: setup
	$(BIN)/python -m eace_opt.demo --out $(DEMO)

bench: setup
	$(BIN)/python benchmarks/exact.py
	$(BIN)/python benchmarks/heuristic.py
	$(BIN)/python benchmarks/coupled.py
	$(BIN)/python benchmarks/mapping.py
	$(BIN)/python benchmarks/exploration.py

clean:
	rm -rf $(VENV) $(DEMO) .pytest_cache .ruff_cache .hypothesis
