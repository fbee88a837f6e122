# Everything goes through .venv so a fresh machine with only python3 and pip works.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

# BlazePose (MediaPipe 0.10.21, the last wheel bundling its pose models; numpy<2) lives in an
# environment of its own so that it never constrains the core's; the tracker runs it as a
# worker process (tracker/camera/blazepose_worker.py).
BLAZEPOSE_VENV  := .venv-blazepose
BLAZEPOSE_STAMP := $(BLAZEPOSE_VENV)/.installed-stamp

# The upstream Zenoh router for the several-hosts tests (6 min on 2 free cores, 17 min on a
# busy machine); those tests use pantomime's Python router when it is missing.
ZENOHD_VERSION := 1.10.2

.PHONY: install test lint demo bench clean blazepose browser hosts-test zenohd

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[all,dev]'
	touch $(STAMP)

install: $(STAMP)

$(BLAZEPOSE_STAMP):
	$(PYTHON) -m venv $(BLAZEPOSE_VENV)
	$(BLAZEPOSE_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(BLAZEPOSE_VENV)/bin/python -m pip install --quiet mediapipe==0.10.21
	$(BLAZEPOSE_VENV)/bin/python -I tracker/camera/blazepose_worker.py --check
	touch $(BLAZEPOSE_STAMP)

blazepose: $(BLAZEPOSE_STAMP)

# Chromium for the console's browser tests (tests/service/test_console.py), from Debian's
# packages: Playwright drives it, and never downloads a browser of its own. Needs root.
browser:
	@command -v chromium >/dev/null || { apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }
	@chromium --version

test: $(STAMP)
	$(BIN)/python -m pytest -q -m "not hosts"

# Several hosts in network namespaces (root): router, tracker, services, vehicle (tests/hosts).
hosts-test: $(STAMP)
	$(BIN)/python -m pytest -q -s -m hosts tests/hosts

zenohd:
	zenohd --version 2>/dev/null | grep -q "v$(ZENOHD_VERSION)" \
	  || cargo install zenohd --version $(ZENOHD_VERSION) --locked

lint: $(STAMP)
	$(BIN)/ruff check recogniser contract tracker sim service evaluation cli tests bench
	$(BIN)/ruff format --check recogniser contract tracker sim service evaluation cli tests bench
	$(BIN)/mypy

demo: $(STAMP)
	$(BIN)/pantomime demo

bench: $(STAMP)
	$(BIN)/python -m bench.run

clean:
	rm -rf $(VENV) $(BLAZEPOSE_VENV) .pytest_cache .mypy_cache .ruff_cache
