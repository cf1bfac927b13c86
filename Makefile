# PokeRRT stack: every target sets itself up (venv + pinned deps + colcon build) idempotently.
SHELL := /bin/bash
.SHELLFLAGS := -e -o pipefail -c
PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
DEPS_STAMP := $(VENV)/.deps-installed
OMPL_STAMP := $(VENV)/.ompl-installed
BUILD_STAMP := install/.build-stamp
SOURCES := $(shell find src -type f -not -path '*/__pycache__/*' 2>/dev/null)
# Source the venv and the colcon overlay, the way a user's shell would.
RUN := source $(VENV)/bin/activate && source install/setup.bash &&

TRIALS ?= 20
SCENARIOS ?= s1,s2,s3,s4,s5,s6
PLANNERS ?= pokerrt,pokerrt_star,informed_pokerrt
SCENARIO ?= s3

.PHONY: venv build test scenes random-scenes clean bench-sim bench-planner bench-rollouts demo bench-stack \
	soak bench-table

venv: $(DEPS_STAMP)

$(DEPS_STAMP): requirements.txt constraints.txt
	@$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 10), "Python >= 3.10 is required"'
	test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --disable-pip-version-check -q -r requirements.txt -c constraints.txt
	touch $@

# The optional OMPL extra (requirements-ompl.txt: OMPL's control planners, ompl_*), which the
# tests and the planner benchmark install; the demo and the nodes do not need it.
.PHONY: venv-ompl
venv-ompl: $(OMPL_STAMP)

$(OMPL_STAMP): $(DEPS_STAMP) requirements-ompl.txt
	$(VPY) -m pip install --disable-pip-version-check -q -r requirements-ompl.txt -c constraints.txt
	touch $@

build: $(BUILD_STAMP)

$(BUILD_STAMP): $(DEPS_STAMP) $(SOURCES) colcon.meta
	source $(VENV)/bin/activate && colcon --log-base log build --base-paths src \
		--build-base build --install-base install --event-handlers console_cohesion- summary-
	touch $@

test: build $(OMPL_STAMP)
	$(RUN) ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST python -m pytest

scenes: build
	$(RUN) python -m poke_sim_bridge.scene_pictures --out docs/scenarios

# Generated scenarios (tables nobody tuned for) and their pictures: COUNT=50 SEED=0 unless given.
COUNT ?= 50
SEED ?= 0
random-scenes: build
	$(RUN) python -m poke_planner.tools.random_scenarios --count $(COUNT) --seed $(SEED) --pictures

bench-sim: build
	$(RUN) python -m poke_sim_bridge.benchmark

clean:
	rm -rf build install log

bench-planner: build $(OMPL_STAMP)
	$(RUN) python -m poke_planner.tools.planner_benchmark --trials $(TRIALS) --scenarios $(SCENARIOS) --planners $(PLANNERS)

# The paper's Table I and II: TRIALS closed-loop trials (plan, poke the disturbed simulator,
# replan) per planner and scenario, on a local Dask cluster of WORKERS processes (2 unless
# given), or on the Dask scheduler at SCHEDULER (tcp://host:8786) if given. A rerun resumes
# from bench_results/table.csv; the figures go to docs/benchmarks.
# PLANNERS: every planner and baseline of Table I (the benchmark's default) unless given.
# SETTINGS="NAME=VALUE ...": planner settings or executor loop values for the whole sweep.
WORKERS ?= 2
bench-table: build $(OMPL_STAMP)
	$(RUN) python -m poke_planner.tools.table_benchmark --trials $(TRIALS) --scenarios $(SCENARIOS) \
		$(if $(filter file,$(origin PLANNERS)),,--planners $(PLANNERS)) --workers $(WORKERS) \
		$(if $(SCHEDULER),--scheduler $(SCHEDULER)) $(foreach s,$(SETTINGS),--setting $(s))

# One plan on 1 and on 2 rollout workers, seed by seed: SEEDS=5 per scenario unless given.
SEEDS ?= 5
bench-rollouts: build
	$(RUN) python -m poke_planner.tools.rollout_benchmark --seeds $(SEEDS) --scenarios $(SCENARIOS) --planners $(PLANNERS)

# One recorded goal on the whole stack; SCENARIO=s3 (four obstacles) unless given.
demo: build
	$(RUN) python -m poke_planner.tools.demo --scenario $(SCENARIO)

# The whole stack under the full disturbance model, TRIALS goals per scenario (5 unless given
# on the command line or in the environment; the 20 above is bench-planner's default), for
# the robust closed loop and the nominal one on the same draws. CONFIGURATIONS=robust,nominal
# and DISTURBANCE=full (or basic) unless given. A rerun resumes from bench_results/stack.csv.
CONFIGURATIONS ?= robust,nominal
DISTURBANCE ?= full
bench-stack: TRIALS := $(if $(filter file,$(origin TRIALS)),5,$(TRIALS))
bench-stack: build
	$(RUN) python -m poke_planner.tools.stack_benchmark --trials $(TRIALS) --scenarios $(SCENARIOS) \
		--configurations $(CONFIGURATIONS) --disturbance $(DISTURBANCE)

# REQUESTS plan requests (1,000 unless given) to a planner_node of its own, valid and
# malformed mixed: resident memory, latency percentiles and answers over time.
REQUESTS ?= 1000
soak: build
	$(RUN) python -m poke_planner.tools.soak --requests $(REQUESTS)
