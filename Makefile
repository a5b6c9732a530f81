# Two commands do everything on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3.11
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
KERNELS := $(VENV)/.kernels
PKGS := src/mm_dynamics src/mm_object_fem src/mm_controller src/mm_sim

.PHONY: venv demo test bench clean

$(STAMP): requirements.txt $(foreach p,$(PKGS),$(p)/setup.py)
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps --config-settings editable_mode=compat $(foreach p,$(PKGS),-e $(p))
	touch $(STAMP)

# numba kernels compiled once into <venv>/var/numba-cache, before any run or test starts processes that load them
$(KERNELS): $(STAMP) src/mm_dynamics/mm_dynamics/kernels.py src/mm_object_fem/mm_object_fem/kernels.py \
             src/mm_object_fem/mm_object_fem/so3.py src/mm_controller/mm_controller/kernels.py
	$(PY) -m mm_dynamics.kernels
	$(PY) -m mm_object_fem.kernels
	$(PY) -m mm_controller.kernels
	touch $(KERNELS)

venv: $(KERNELS)

demo: $(KERNELS)
	rm -rf out/ex1_circle out/two_mm_beam out/two_mm_beam_run out/two_mm_beam_plots
	$(VENV)/bin/mm sim config/scenarios/example1_circle.yaml --duration 60 --record out/ex1_circle --plot out/ex1_circle/plots
	ROS_AUTOMATIC_DISCOVERY_RANGE=$${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST} \
	  $(VENV)/bin/mm launch config/scenarios/two_mm_beam.yaml --record out/two_mm_beam --run-dir out/two_mm_beam_run \
	  --plot out/two_mm_beam_plots

test: $(KERNELS)
	$(PY) -m pytest -q -n 2 tests

bench: $(KERNELS)
	$(PY) bench/bench_dynamics.py
	$(PY) bench/bench_fem.py
	$(PY) bench/bench_team.py
	$(PY) bench/bench_budget.py
	$(PY) bench/bench_controller.py
	$(PY) bench/bench_graph.py
	$(PY) bench/bench_recorder.py

clean:
	rm -rf out build install log
