# Everything goes through .venv so a fresh machine with only python3 and pip works.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp

# BlazePose (MediaPipe 0.10.21, the last wheel bundling its full pose model; numpy<2), the
# camera tracker's default backend, lives in an environment of its own so that it never
# constrains the core's; the tracker runs it as a worker process
# (tracker/camera/blazepose_worker.py). make install builds it too (~1 GB; a minute with a
# warm pip cache). mediapipe 0.10.21 has wheels for Python 3.9-3.12 only:
# BLAZEPOSE_PYTHON=python3.12 where python3 is newer.
BLAZEPOSE_PYTHON ?= $(PYTHON)
BLAZEPOSE_VENV  := .venv-blazepose
BLAZEPOSE_STAMP := $(BLAZEPOSE_VENV)/.installed-stamp

# The upstream Zenoh router for the several-hosts tests (6 min on 2 free cores, 17 min on a
# busy machine); those tests use pantomime's Python router when it is missing.
ZENOHD_VERSION := 1.10.2

.PHONY: install test lint demo bench clean blazepose blazepose-models browser hosts-test zenohd

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[all,dev]'
	touch $(STAMP)

# The core, then BlazePose. A machine where BlazePose cannot be built still gets the core
# (the tracker then says `make blazepose` and offers --backend thesis); CI builds it with
# `make blazepose`, which fails loudly.
install: $(STAMP)
	@$(MAKE) --no-print-directory blazepose || echo "make install: BlazePose's environment \
	could not be built (see above); the camera tracker needs it by default: make blazepose"

$(BLAZEPOSE_STAMP):
	$(BLAZEPOSE_PYTHON) -m venv $(BLAZEPOSE_VENV)
	$(BLAZEPOSE_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(BLAZEPOSE_VENV)/bin/python -m pip install --quiet mediapipe==0.10.21
	$(BLAZEPOSE_VENV)/bin/python -I tracker/camera/blazepose_worker.py --check
	touch $(BLAZEPOSE_STAMP)

blazepose: $(BLAZEPOSE_STAMP)

# BlazePose's lite and heavy models (--model lite|heavy): MediaPipe downloads them into its
# environment on first use, so this needs the network, once.
blazepose-models: $(BLAZEPOSE_STAMP)
	for model in lite heavy; do \
	  $(BLAZEPOSE_VENV)/bin/python -I tracker/camera/blazepose_worker.py --model $$model --check; \
	done

# Chromium for the console's browser tests (tests/service/test_console.py), from Debian's
# packages: Playwright drives it, and never downloads a browser of its own. Needs root.
browser:
	@command -v chromium >/dev/null || { apt-get update -qq && \
		DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }
	@chromium --version

test: install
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

demo: install
	$(BIN)/pantomime demo

bench: $(STAMP)
	$(BIN)/python -m bench.run

clean:
	rm -rf $(VENV) $(BLAZEPOSE_VENV) .pytest_cache .mypy_cache .ruff_cache
