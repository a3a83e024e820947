VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# Ray (optional extra) must never send usage statistics out of this machine.
export RAY_USAGE_STATS_ENABLED := 0

.PHONY: run test test-load bench docs lint format clean screenshots

$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[app,dev,distributed]"
	touch $(STAMP)

run: $(STAMP)
	$(PY) -m app

# Two pytest-xdist workers (this machine has 2 cores; PYTEST_WORKERS=0 runs in one process).
# --dist loadgroup keeps together what shares a fixture: the Ray tests, and the tests of a
# module with a browser, a server or a cluster of its own (tests/conftest.py).
# PYTEST_ARGS: more pytest arguments, e.g. PYTEST_ARGS="tests/app tests/distributed".
PYTEST_WORKERS ?= 2
PYTEST := $(PY) -m pytest -q -n $(PYTEST_WORKERS) --dist loadgroup $(PYTEST_ARGS)

test: $(STAMP)
	$(PYTEST)

# The whole suite with two CPU-bound processes beside it (a busy shared CI machine). The
# target starts them and stops them by process id, whatever the outcome. Time limits in the
# tests scale with TEST_TIMEOUT_SCALE (default 1).
test-load: $(STAMP)
	@$(PY) -c 'while True: pass' & hog1=$$!; \
	$(PY) -c 'while True: pass' & hog2=$$!; \
	trap 'kill $$hog1 $$hog2 2>/dev/null' EXIT INT TERM; \
	echo "test-load: CPU-bound processes $$hog1 $$hog2; load average $$(cut -d' ' -f1-3 /proc/loadavg)"; \
	start=$$(date +%s); $(PYTEST); status=$$?; \
	echo "test-load: $$(($$(date +%s) - start)) s; load average $$(cut -d' ' -f1-3 /proc/loadavg)"; \
	exit $$status

bench: $(STAMP)
	$(PY) -m bench

# The API reference (docs/reference/, from the docstrings) and the tutorial's screenshots.
docs: $(STAMP)
	$(PY) -m tools.apiref
	$(PY) -m tools.screenshots

screenshots: $(STAMP)  # docs/img/editor-*.png and worldview.png (headless Chromium)
	$(PY) -m bench.screenshots

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

format: $(STAMP)
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

clean:
	rm -rf $(VENV)
