# Set-up, tests, demo and benchmarks. Every target creates the virtualenv first when needed,
# from the lock: uv.lock (Python packages, exact versions and hashes), requirements/uv.txt
# (the installer itself, hashed) and requirements/debian.txt (Debian packages).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
UVDIR  := .uv
UV     := $(UVDIR)/bin/uv
STAMP  := $(VENV)/.installed
DEMO   := demo-output
LATEST := .venv-latest
export UV_PYTHON_DOWNLOADS := never

.PHONY: setup test test-latest demo bench lint lock clean

setup: $(STAMP)

$(UV): requirements/uv.txt
	$(PYTHON) -m pip install -q --disable-pip-version-check --root-user-action=ignore --no-deps --require-hashes \
		--target $(UVDIR) --upgrade -r requirements/uv.txt
	@touch $(UV)

$(STAMP): pyproject.toml uv.lock requirements/debian.txt $(UV)
	@scripts/debian-packages.sh install runtime
	$(UV) sync -q --frozen --extra all --compile-bytecode --python $(PYTHON)
	$(BIN)/eace solvers --compile
	@touch $(STAMP)

# Every test, on both cores, after the lint; the browser test needs Chromium, installed here
# (not for the demo) while the lint runs.
test: setup
	@scripts/debian-packages.sh install browser > $(VENV)/browser.log 2>&1 & apt=$$!; \
	$(MAKE) --no-print-directory lint; lint=$$?; \
	wait $$apt; apt=$$?; cat $(VENV)/browser.log; \
	test $$lint -eq 0 && test $$apt -eq 0
	$(BIN)/python -m pytest -q -n 2 --durations=15

# Style, layering (import-linter contracts in pyproject.toml: no cycles, layers) and types.
lint: setup
	$(BIN)/ruff check eace_opt tests benchmarks
	$(BIN)/ruff format --check eace_opt tests benchmarks
	$(BIN)/lint-imports
	$(BIN)/mypy

demo: setup
	$(BIN)/python -m eace_opt.demo --out $(DEMO)

# The newest releases that pyproject.toml allows, without the lock, in a throwaway virtualenv:
# lint and every test there, so upstream breakage shows here before users meet it.
test-latest: $(STAMP)
	@uptime > $(VENV)/latest-uptime-before.txt
	@scripts/debian-packages.sh install runtime
	@scripts/debian-packages.sh install browser
	rm -rf $(LATEST)
	$(UV) venv -q --python $(PYTHON) $(LATEST)
	VIRTUAL_ENV=$(LATEST) $(UV) pip install -q --upgrade --refresh --compile-bytecode -e '.[all]'
	VIRTUAL_ENV=$(LATEST) $(UV) pip list --format=freeze > $(LATEST)/versions.txt
	VIRTUAL_ENV=$(VENV) $(UV) pip list --format=freeze > $(LATEST)/locked.txt
	$(PYTHON) scripts/version-table.py $(LATEST)/locked.txt $(LATEST)/versions.txt \
		> $(LATEST)/versions.md
	@head -1 $(LATEST)/versions.md; echo "table: $(LATEST)/versions.md"
	$(LATEST)/bin/eace solvers --compile
	$(LATEST)/bin/ruff check eace_opt tests benchmarks
	$(LATEST)/bin/ruff format --check eace_opt tests benchmarks
	$(LATEST)/bin/lint-imports
	$(LATEST)/bin/mypy
	$(LATEST)/bin/python -m pytest -q -n 2 --durations=15
	@echo "uptime before: $$(cat $(VENV)/latest-uptime-before.txt)"; echo "uptime after: $$(uptime)"

# Refresh the lock to the newest releases the ranges allow (then `make test` before committing).
lock: $(UV)
	$(UV) lock --upgrade
	@scripts/debian-packages.sh refresh

bench: setup
	$(BIN)/python benchmarks/exact.py
	$(BIN)/python benchmarks/heuristic.py
	$(BIN)/python benchmarks/coupled.py
	$(BIN)/python benchmarks/mapping.py
	$(BIN)/python benchmarks/exploration.py

clean:
	rm -rf $(VENV) $(LATEST) $(UVDIR) $(DEMO) .pytest_cache .ruff_cache .hypothesis
