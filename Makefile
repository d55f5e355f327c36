# Two commands on a fresh machine: `make demo` (the main job on the sample logs) and `make test`.
# Both create the virtual environment first; nothing else to set up.
VENV ?= .venv
PY := $(VENV)/bin/python
BREC := $(VENV)/bin/brec-inspect
# On this kind of machine the CPU build of torch lies on disk; constraints/cpu.txt makes pip take it
# instead of a multi-GB CUDA build. Set CONSTRAINTS= to let pip choose (e.g. for a GPU build elsewhere).
CONSTRAINTS ?= -c constraints/cpu.txt

.PHONY: install demo test lint browser library samples figures bench clean

$(VENV)/.installed: pyproject.toml constraints/cpu.txt
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q $(CONSTRAINTS) -e '.[dev]'
	touch $@

install: $(VENV)/.installed

demo: install
	$(BREC) sample_logs/l_demonstration.csv

# Debian's packages for the tests that open the real programs: chromium (the web viewer and the report pages
# in a headless browser), Xvfb, xwininfo and Mesa's CPU Vulkan driver (a native viewer window on a virtual
# screen). Without them those tests skip, with a warning here.
SYSTEM_PACKAGES := chromium xvfb x11-utils mesa-vulkan-drivers
browser:
	@missing=""; for p in $(SYSTEM_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing >/dev/null; } \
	      || echo "WARNING: could not install$$missing: the tests that need them will be skipped"; \
	  else echo "WARNING:$$missing missing and not root: the tests that need them will be skipped"; fi; fi

lint: install
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

test: install browser
	$(VENV)/bin/ruff check .
	$(VENV)/bin/pytest -q

samples: install
	$(PY) -m lab.generate_samples

library: install
	$(PY) -m lab.default_library

figures: install
	$(PY) -m lab.paper_figures

bench: install
	for b in bench/[a-z]*.py; do m=$$(basename $$b .py); echo "== bench.$$m"; $(PY) -m bench.$$m || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache artifacts
