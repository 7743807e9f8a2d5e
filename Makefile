# explore: one-command setup, build and test. See README.md.
#   make setup   install Debian packages, create .venv, build the catkin workspace ws/ (idempotent)
#   make test    gtest + pytest + rostest; fails if any test fails or if none ran
#   make train   roslaunch explore train.launch on simple (runs/train_simple; RESUME=true continues)
#   make train-thesis-simple | train-thesis-simple-kp | train-thesis-complex | train-generalist
#                the training recipes on the core backend, each within BUDGET seconds of wall
#                time (default 7200; RESUME=true continues where the budget stopped it)
#   make demo    the simulator with rviz, driven by keyboard teleop in this terminal
#   make lint    ruff on the Python code
SHELL := /bin/bash
ROOT := $(CURDIR)
VENV := $(ROOT)/.venv
WS := $(ROOT)/ws
PY := $(VENV)/bin/python
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)
JOBS ?= $(shell nproc)
PY_MINOR := $(shell /usr/bin/python3 -c 'import sys; print(sys.version_info[1])' 2>/dev/null)

APT_PACKAGES := catkin ros-base-dev python3-rospy python3-roslaunch rosbash python3-rosbag \
  librosbag-dev libroscpp-dev libtf2-ros-dev libtf2-msgs-dev python3-tf2-ros libnav-msgs-dev python3-nav-msgs \
  libsensor-msgs-dev python3-sensor-msgs python3-geometry-msgs ros-move-base-msgs \
  python3-actionlib libactionlib-dev libmove-base-msgs-dev python3-move-base-msgs \
  libactionlib-msgs-dev python3-actionlib-msgs python3-rostest rospack-tools ros-message-generation \
  ros-message-runtime ros-std-srvs libstd-srvs-dev python3-std-srvs libstd-msgs-dev \
  python3-std-msgs libvisualization-msgs-dev python3-visualization-msgs \
  libtf2-geometry-msgs-dev python3-tf2-geometry-msgs ros-robot-state-publisher \
  libceres-dev libompl-dev libbullet-dev libeigen3-dev libyaml-cpp-dev libpng-dev \
  pybind11-dev python3-pybind11 libgtest-dev libgmock-dev googletest python3-venv python3-dev \
  cmake g++ make rviz xvfb xauth imagemagick
ifeq ($(PY_MINOR),13)
  APT_PACKAGES += python3-torch
endif

.PHONY: setup apt venv build test lint demo train clean train-thesis-simple \
  train-thesis-simple-kp train-thesis-complex train-generalist

setup: apt venv build

apt:
	@missing=""; for p in $(APT_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q 'install ok installed' || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "apt: installing$$missing"; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq --no-install-recommends $$missing; \
	else echo "apt: all Debian packages present"; fi

# The venv sees the system site (rospy, catkin_pkg); torch is pinned apart from requirements.txt.
venv: $(VENV)/.stamp
$(VENV)/.stamp: requirements.txt
	@[ -x $(PY) ] || /usr/bin/python3 -m venv --system-site-packages $(VENV)
	@if [ "$(PY_MINOR)" = 11 ]; then $(PY) -m pip install -q torch==2.13.0; \
	 else $(PY) -c 'import torch' || { echo "torch missing: install python3-torch"; exit 1; }; fi
	$(PY) -m pip install -q -r requirements.txt
	@touch $@

build: venv
	@# ws/src/explore mirrors the repository root with one link per top-level entry, leaving
	@# out ws/ itself: a link to the root would put the workspace inside its own package, and
	@# rosrun/roslaunch would then find every executable twice.
	@mkdir -p $(WS)/src/explore
	@find $(WS)/src/explore -maxdepth 1 -type l ! -exec test -e {} \; -delete
	@for f in $(ROOT)/*; do case "$${f##*/}" in ws) ;; *) ln -sfn "$$f" $(WS)/src/explore/; esac; done
	@cd $(WS) && catkin_make -j$(JOBS) -DCMAKE_BUILD_TYPE=Release \
	  -DPYTHON_EXECUTABLE=$(PY) -DEXPLORE_VENV_DIR=$(VENV) \
	  -Dpybind11_DIR=$$($(PY) -m pybind11 --cmakedir) > $(WS)/build.log 2>&1 \
	  || { tail -n 60 $(WS)/build.log; exit 1; }
	@# catkin's env.sh sources setup.sh with the command's own arguments, so `env.sh CMD --help`
	@# reaches _setup_util.py and breaks the environment; source it from a function instead.
	@sed -i 's|^\. "$$_CATKIN_SETUP_DIR/setup.sh"$$|_explore_setup() { . "$$_CATKIN_SETUP_DIR/setup.sh"; }; _explore_setup|' $(WS)/devel/env.sh
	@echo "build: ok (log in ws/build.log)"

test: build
	@bash test/run_all.sh

lint: venv
	$(VENV)/bin/ruff check src scripts test
	$(VENV)/bin/ruff format --check src scripts test

demo: build
	@$(WS)/devel/env.sh roslaunch explore sim.launch rviz:=true world:=$(or $(WORLD),simple) & \
	  launch=$$!; trap 'kill -INT $$launch; wait $$launch' EXIT; sleep 3; \
	  $(WS)/devel/env.sh rosrun explore teleop

train: build
	$(WS)/devel/env.sh roslaunch explore train.launch world:=$(or $(WORLD),simple) \
	  run_dir:=$(ROOT)/runs/train_$(or $(WORLD),simple) resume:=$(or $(RESUME),false) $(TRAIN_ARGS)

# Training recipes (issue 9): core backend, runs/<recipe>, a wall-time budget, resumable.
BUDGET ?= 7200
RECIPE = $(WS)/devel/env.sh rosrun explore train --backend core --wall_time_s $(BUDGET) \
  $(if $(filter true,$(RESUME)),--resume) $(TRAIN_ARGS)
# Thesis 4.3.1: the simple map with the entropy reward (eq. 3.8), the thesis's 10000 decisions.
train-thesis-simple: build
	$(RECIPE) --world simple --reward entropy --steps 10000 --run_dir $(ROOT)/runs/thesis_simple
# Thesis 4.3.1, the other reward: known points (eq. 3.9).
train-thesis-simple-kp: build
	$(RECIPE) --world simple --reward known_points --steps 10000 --run_dir $(ROOT)/runs/thesis_simple_kp
# Thesis 4.4.3: the complex map with the residual extractor and random starts.
train-thesis-complex: build
	$(RECIPE) --world complex --network resnet --start_mode random --steps 20000 \
	  --run_dir $(ROOT)/runs/thesis_complex
# The generalist: generated buildings (training seeds), the size-free qmap network warm-started
# from the shipped complex-map model, acting among valid goals only (as when deployed), ENVS
# environments (default 2).
ENVS ?= 2
train-generalist: build
	$(RECIPE) --world gen:0:10000 --init_from $(ROOT)/models/qmap_complex.pt --start_mode random \
	  --set actions.mask_invalid=true --set actions.frontier_targets_only=true \
	  --set 'state.window_size_m=[25.6,25.6]' --set state.input_size_px=128 \
	  --steps 50000 --envs $(ENVS) --run_dir $(ROOT)/runs/generalist

clean:
	rm -rf $(WS)
