# Two entry points: `make run` (install + main job) and `make test` (install + whole suite).
PY ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

export MUJOCO_GL ?= osmesa
export OMP_NUM_THREADS ?= 1

.PHONY: venv run test lint bench report clean

$(STAMP): requirements.lock pyproject.toml
	@command -v $(PY) >/dev/null 2>&1 || { echo "need $(PY) on PATH"; exit 1; }
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/python -m pip install -qq --upgrade pip==26.3
	$(BIN)/python -m pip install -qq -r requirements.lock
	$(BIN)/python -m pip install -qq --no-deps -e .
	touch $(STAMP)

venv: $(STAMP)

run: $(STAMP)
	$(BIN)/python experiments/run.py layout=partial_L $(ARGS)

test: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q $(ARGS)

bench: $(STAMP)
	$(BIN)/python experiments/benchmark.py $(ARGS)

# The standard sweep (shipped layouts x solvers + 50 random layouts), the learning experiment
# and the analysis -> recordings/report/report.md. SIM=mujoco for MuJoCo; ARGS="--random 3".
SIM ?= kinematic
report: $(STAMP)
	$(BIN)/python analysis/report.py --sim $(SIM) $(ARGS)

clean:
	rm -rf $(VENV)
