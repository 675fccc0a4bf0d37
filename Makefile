# Two entry points: `make run` (install + main job) and `make test` (install + whole suite).
PY ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
CLUSTER_STAMP := $(VENV)/.installed-cluster

# No MUJOCO_GL here: nothing but a render needs OpenGL, and a render picks EGL or OSMesa itself.
export OMP_NUM_THREADS ?= 1

.PHONY: venv cluster run test lint bench report fuzz clean

# One line per step; pip itself quiet (-qq: only errors).
$(STAMP): requirements.lock pyproject.toml
	@command -v $(PY) >/dev/null 2>&1 || { echo "need $(PY) on PATH"; exit 1; }
	@if test -x $(BIN)/python; then echo "[1/4] using the virtual environment $(VENV)"; \
	else echo "[1/4] creating the virtual environment $(VENV) ($$($(PY) --version))"; \
	$(PY) -m venv $(VENV); fi
	@echo "[2/4] upgrading pip to 26.3"
	@$(BIN)/python -m pip install -qq --disable-pip-version-check --upgrade pip==26.3
	@echo "[3/4] installing $$(grep -cE '^[A-Za-z0-9].*==' requirements.lock) pinned packages from requirements.lock (1-2 minutes the first time)"
	@$(BIN)/python -m pip install -qq --disable-pip-version-check -r requirements.lock
	@echo "[4/4] installing the project (editable)"
	@$(BIN)/python -m pip install -qq --disable-pip-version-check --no-deps -e .
	@touch $(STAMP)

# The cluster extra (hydra/launcher=ray, docs/cluster.md): both locks in one resolve.
$(CLUSTER_STAMP): $(STAMP) requirements-cluster.lock
	@echo "[cluster] installing $$(grep -cE '^[A-Za-z0-9].*==' requirements-cluster.lock) pinned cluster packages from requirements-cluster.lock (Ray; about 390 MB, under a minute)"
	@$(BIN)/python -m pip install -qq --disable-pip-version-check -r requirements.lock -r requirements-cluster.lock
	@touch $(CLUSTER_STAMP)

venv: $(STAMP)

cluster: $(CLUSTER_STAMP)

run: $(STAMP)
	$(BIN)/python experiments/run.py layout=partial_L $(ARGS)

# The suite in TEST_JOBS processes (pytest-xdist; 2 on this 2-core class of machine; 1 = serial).
TEST_JOBS ?= 2
test: $(CLUSTER_STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -q -n $(TEST_JOBS) $(ARGS)

# The randomized safety campaign (experiments/fuzz.py): hostile layouts, knowledge, arguments,
# damaged recordings, concurrent runs; a table of outcomes. ARGS="--cases 100 --seed 7".
fuzz: $(STAMP)
	$(BIN)/python experiments/fuzz.py $(ARGS)

bench: $(STAMP)
	$(BIN)/python experiments/benchmark.py $(ARGS)

# The standard sweep (shipped layouts x solvers + 50 random layouts), the learning experiment
# and the analysis -> recordings/report/report.md, docs/results.md and the README's results
# block. SIM=mujoco for MuJoCo; ARGS="--random 3".
SIM ?= kinematic
report: $(STAMP)
	$(BIN)/python experiments/report.py --sim $(SIM) --results docs/results.md --readme README.md $(ARGS)

clean:
	rm -rf $(VENV)
