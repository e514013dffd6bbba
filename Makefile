# Two commands (README): `make run` runs the default scenario end to end, `make test` the tests.
# Each sets up what it needs first (scripts/bootstrap.sh is idempotent).
VENV ?= $(CURDIR)/.venv
export SPACEBOT_VENV := $(VENV)
export AMENT_PREFIX_PATH := $(VENV)
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export SPACEBOT_REQUIRE_MSGS ?= 1

.PHONY: setup run sim test lint bench
setup:
	@bash scripts/bootstrap.sh

# The product: the ROS 2 node graph (plant, planner, controller, recorder) on the default
# scenario, lockstep, 40 s; prints the result table and the bag's path.
run: setup
	$(VENV)/bin/spacebot-bringup

# The same scenario in the in-process simulator (no DDS; a few seconds).
sim: setup
	$(VENV)/bin/spacebot-sim

test: setup
	$(VENV)/bin/python -m pytest -q test

lint: setup
	$(VENV)/bin/ruff check spacebot_ros test bench

bench: setup
	@for b in bench/bench_*.py; do echo "== $$b"; $(VENV)/bin/python $$b || exit 1; done
