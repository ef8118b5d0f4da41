# One set of commands for people, hooks and CI.
#   make demo   - the main job: swim every built-in robot, the 6-link speed table, LOS path
#                 following on the thesis path, a settled heart beat, a short RL-vs-LOS
#                 benchmark table, env throughput
#   make test   - lint, Rust tests (unit + physics invariants) and Python tests
#   make lint   - cargo fmt --check, cargo clippy -D warnings, ruff
#   make bench  - criterion benchmarks of the physics step and the env step
#   make build  - (re)build the Python extension into the project's virtual environment
# Every target installs what it needs into ./.venv (python3 -m venv) first.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
CARGO  ?= cargo

.PHONY: build demo test test-rust test-py lint fmt bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

build: $(BIN)/python
	$(BIN)/pip install --quiet -e ".[test,plot,rl]"

demo: build
	@for robot in six_link purcell ipmc_3link; do \
		echo "== flagellum swim $$robot"; $(BIN)/flagellum swim $$robot || exit 1; echo; \
	done
	@echo "== flagellum speeds six_link (README table)"
	$(BIN)/flagellum speeds six_link
	@echo "== flagellum follow --path thesis (nested LOS controller, Figure 6.7 waypoints)"
	$(BIN)/flagellum follow --path thesis
	@echo "== flagellum cvs (cardiovascular model, settled beat)"
	$(BIN)/flagellum cvs
	@echo "== flagellum baseline (the LOS policy on PathFollowing and VesselNavigation)"
	$(BIN)/flagellum baseline --episodes 3
	@echo "== flagellum benchmark (a short run: learned policies vs LOS; the full one: flagellum benchmark --suite all)"
	$(BIN)/flagellum benchmark --suite vessel --episodes 4 --modes waveform --no-progress
	@echo "== flagellum bench (env-steps/s; the full table: flagellum bench)"
	$(BIN)/flagellum bench --batch 1,256 --threads 1,2 --seconds 0.5 --no-mujoco

lint: build
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings
	$(BIN)/ruff check py-wrappers tests agents
	$(BIN)/ruff format --check py-wrappers tests agents

fmt: build
	$(CARGO) fmt --all
	$(BIN)/ruff check --fix py-wrappers tests agents

test-rust:
	$(CARGO) test -p flagellum-core --release

# pytest exits 5 when it collected no test: that is a failure here, like any non-zero code.
test-py: build
	$(BIN)/pytest; code=$$?; \
	if [ $$code -eq 5 ]; then echo "pytest collected no tests: failing" >&2; fi; exit $$code

test: lint test-rust test-py

bench:
	$(CARGO) bench -p flagellum-core --bench step --bench env

clean:
	rm -rf $(VENV) target
