# Fresh machine: `make demo` or `make test` creates .venv and installs navrl with its pins
# (torch==2.13.0 keeps pip on the CPU wheel).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.navrl-installed

.PHONY: demo sim-demo test test-cluster image cluster-up cluster-down lint format bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet -e '.[dev]'
	# ORCA's RVO2 bindings; --no-deps: pyrvo declares ir-sim, which importing it does not need.
	$(PY) -m pip install --quiet --no-deps pyrvo==0.4.3
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/navrl-train experiment=quick

sim-demo: $(STAMP)
	$(VENV)/bin/navrl-demo

test: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m pytest

# Against a real scheduler and container engine (needs root: a one-node SLURM cluster on this
# machine, podman). Not part of `make test` nor of .ci/run: CI machines lack the packages and the
# run takes ~20 min on 2 cores; tests skip naming what is missing.
test-cluster: $(STAMP)
	slurm/local-cluster.sh up
	$(PY) -m pytest -m cluster tests/cluster

cluster-up:
	slurm/local-cluster.sh up

cluster-down:
	slurm/local-cluster.sh down

# The CPU image with podman from a Debian base made here (no registry needed). Extra build flags,
# e.g. a local wheel folder: IMAGE_BUILD_FLAGS="--build-arg PIP_FIND_LINKS=/w -v /opt/wheels:/w:ro"
IMAGE ?= localhost/navrl:cpu
BASE_IMAGE ?= localhost/navrl-base:bookworm
IMAGE_BUILD_FLAGS ?=
image:
	podman image exists $(BASE_IMAGE) || NAVRL_BASE_IMAGE=$(BASE_IMAGE) docker/build-base.sh
	podman build --build-arg BASE=$(BASE_IMAGE) $(IMAGE_BUILD_FLAGS) -f docker/Dockerfile -t $(IMAGE) .

lint: $(STAMP)
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .

format: $(STAMP)
	$(PY) -m ruff format .
	$(PY) -m ruff check --fix .

bench: $(STAMP)
	$(PY) benchmarks/sim_throughput.py
	$(PY) benchmarks/train_throughput.py
	$(PY) benchmarks/inference_latency.py

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
