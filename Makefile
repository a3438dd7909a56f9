# `make demo` and `make test` create .venv when it is missing and install into it.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test
export OMP_NUM_THREADS=1
export OPENBLAS_NUM_THREADS=1
export MKL_NUM_THREADS=1
# pytest workers (pytest-xdist); tests/conftest.py orders and groups the tests
JOBS ?= 2

.PHONY: demo test lint bench clean docker-demo docker-test

$(BIN)/python:
	$(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e .
	touch $@

# the browser tests of `swarm view` drive Debian's chromium (Playwright's own download needs the net)
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
$(TEST_STAMP): pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e ".[test]"
	command -v chromium >/dev/null 2>&1 || { $(SUDO) apt-get update -q && \
		DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q chromium; }
	touch $@ $(STAMP)

demo: $(STAMP)
	$(BIN)/swarm demo

test: $(TEST_STAMP)
	$(BIN)/ruff check swarm world tests
	$(BIN)/python -m pytest -q -n $(JOBS) --dist loadgroup --durations=20

lint: $(TEST_STAMP)
	$(BIN)/ruff check swarm world tests

# containers (Docker + compose v2; ../shared/tools/docker-engine.sh sets them up without Docker Hub)
docker-demo:
	mkdir -p runs/compose
	SWARM_UID=$$(id -u) SWARM_GID=$$(id -g) docker compose -f docker/compose.demo.yaml up --build

docker-test: $(TEST_STAMP)
	mkdir -p runs/compose
	$(BIN)/python -m pytest -q -p no:cacheprovider docker/test_compose.py

bench: $(STAMP)
	$(BIN)/swarm bench world --robots 1,10,20,50
	$(BIN)/swarm bench fleet configs/ctf3.toml --robots 1,5,10,20

clean:
	rm -rf $(VENV) runs .pytest_cache
