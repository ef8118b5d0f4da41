# One set of commands for people, hooks and CI.
#   make demo   - the main job: swim every built-in robot, the 6-link speed table, LOS path
#                 following on the thesis path, a settled heart beat, a short RL-vs-LOS
#                 benchmark table, env throughput
#   make test   - lint (with typecheck), Rust tests (unit + physics invariants) and Python tests
#   make test-thesis - the torque-driven thesis path (docs/guidance.md section 4, 43 s to
#                 6 min by the machine's speed and load; bounded by a 30 min timeout), outside `make test`; .ci/run runs both
#   make lint   - cargo fmt --check, cargo clippy -D warnings, ruff, and make typecheck
#   make bench  - criterion benchmarks of the physics step and the env step
#   make soak   - reliability soak (SOAK_MINUTES, default 1): random and extreme actions on
#                 every task and mode; fails on a NaN, a panic or RSS growth > 64 MB
#   make build  - (re)build the Python extension into the project's virtual environment
#   make wheel  - the abi3 wheel (cp310-abi3: CPython >= 3.10) and the sdist, into dist/
#   make wheel-smoke - the wheel installed with [rl] (WHEEL_SMOKE_EXTRA=envs: [envs]) into fresh venvs of Python 3.10 and 3.13,
#                 run outside the checkout without the Rust toolchain (scripts/wheel_smoke.sh)
#   make docs   - the documentation site (mkdocs, warnings are errors) into site/
#   make typecheck - mypy on the package and mypy.stubtest on the stub _core.pyi (part of lint)
#   make test-rllib - Ray RLlib on a local two-node Ray cluster, in ./.venv-rllib (Ray pins
#                 its own gymnasium); needs root for the loopback-only network namespace
# Every target installs what it needs into ./.venv (python3 -m venv) first.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
CARGO  ?= cargo

.PHONY: build demo test test-rust test-py test-thesis lint fmt bench soak clean rllib-venv test-rllib \
	wheel wheel-smoke docs typecheck

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

# An extension built before abi3 (_core.cpython-3XX-*.so) would shadow _core.abi3.so: removed.
build: $(BIN)/python
	rm -f py-wrappers/flagellum/_core.cpython-*.so
	$(BIN)/pip install --quiet -e ".[test,plot,rl,zoo,docs]"

# The wheel reuses target/release of `make build` (same profile, same abi3 features, same
# interpreter), so it costs a relink, not a rebuild. dist/ holds this version's files only.
DIST := dist
wheel: build
	rm -rf $(DIST)
	$(BIN)/maturin build --release --interpreter $(BIN)/python --out $(DIST)
	$(BIN)/maturin sdist --out $(DIST)
	$(BIN)/python scripts/check_dist.py $(DIST)

# The site: the env cards (docs/gen/, each env's docstring and a GIF it renders itself), then
# mkdocs with warnings as errors (mkdocs.yml: strict).
docs: build
	$(BIN)/python docs/scripts/env_cards.py
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

WHEEL_PYTHONS ?= 3.10 3.13
WHEEL_SMOKE_EXTRA ?= rl
wheel-smoke: wheel
	WHEEL_SMOKE_EXTRA=$(WHEEL_SMOKE_EXTRA) scripts/wheel_smoke.sh \
		$(DIST)/flagellum-*-abi3-*.whl $(WHEEL_PYTHONS)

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
	$(BIN)/flagellum benchmark --suite sharp,vessel-upstream-hard --episodes 4 --modes waveform --no-progress
	@echo "== flagellum bench (env-steps/s; the full table: flagellum bench)"
	$(BIN)/flagellum bench --batch 1,256 --threads 1,2 --seconds 0.5 --no-mujoco --path-batch 64 --path-modes waveform,heading

# typecheck is a prerequisite, not a recursive $(MAKE): `build` (phony) runs once per make run.
lint: build typecheck
	$(CARGO) fmt --all -- --check
	$(CARGO) clippy --workspace --all-targets -- -D warnings
	$(BIN)/ruff check py-wrappers tests agents scripts
	$(BIN)/ruff format --check py-wrappers tests agents scripts

# mypy on py-wrappers/flagellum at the level pyproject's [tool.mypy] states, and the stub
# _core.pyi checked against the built module by mypy.stubtest (its accepted differences, each
# with its reason: py-wrappers/stubtest-allowlist.txt). Both come with `make build` ([test]
# has mypy) and write only .mypy_cache/ (git-ignored, outside the package), so nothing rebuilds.
typecheck: build
	$(BIN)/mypy
	$(BIN)/python -m mypy.stubtest flagellum._core --allowlist py-wrappers/stubtest-allowlist.txt

fmt: build
	$(CARGO) fmt --all
	$(BIN)/ruff check --fix py-wrappers tests agents scripts

test-rust:
	$(CARGO) test -p flagellum-core --release

# pytest exits 5 when it collected no test: that is a failure here, like any non-zero code.
test-py: build
	$(BIN)/pytest; code=$$?; \
	if [ $$code -eq 5 ]; then echo "pytest collected no tests: failing" >&2; fi; exit $$code

test: lint test-rust test-py

# The one #[ignore]d test: Figure 6.7's path with PID + DC motors (3.2 million controller
# samples). `timeout` fails the step if it hangs or slows down past 30 min.
test-thesis:
	timeout 1800 $(CARGO) test -p flagellum-core --release --test guidance_torque -- --ignored thesis
SOAK_MINUTES ?= 1

soak: build
	$(BIN)/flagellum soak --minutes $(SOAK_MINUTES) --max-rss-growth-mb 64

bench:
	$(CARGO) bench -p flagellum-core --bench step --bench env

# Ray RLlib pins gymnasium (1.2.2 for Ray 2.60/2.61) while .venv tests the latest: RLlib gets
# a second environment. Its tests run in a network namespace with only loopback up (Ray
# binds every interface otherwise); the cluster test starts a head and a worker node.
RLLIB_VENV := .venv-rllib
RLLIB_BIN  := $(RLLIB_VENV)/bin

$(RLLIB_BIN)/python:
	$(PYTHON) -m venv $(RLLIB_VENV)
	$(RLLIB_BIN)/pip install --quiet --upgrade pip

rllib-venv: $(RLLIB_BIN)/python
	$(RLLIB_BIN)/pip install --quiet -e ".[test,plot,rllib]"

# The RLlib tests, then the env tests again under RLlib's gymnasium.
test-rllib: rllib-venv
	unshare --net bash -c 'ip link set lo up && $(RLLIB_BIN)/pytest -m rllib tests/test_rllib.py'; \
	code=$$?; if [ $$code -eq 5 ]; then echo "pytest collected no tests: failing" >&2; fi; \
	[ $$code -eq 0 ] || exit $$code; \
	$(RLLIB_BIN)/pytest -q tests/test_envs.py tests/test_path_vector.py tests/test_vector_conveniences.py tests/test_state.py; \
	code=$$?; if [ $$code -eq 5 ]; then echo "pytest collected no tests: failing" >&2; fi; exit $$code

clean:
	rm -rf $(VENV) $(RLLIB_VENV) target
