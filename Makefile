# smest: `make demo` (set-up + the main job) and `make test` (set-up + the whole gate).
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
OUT    ?= out
# Property-test depth: SMEST_CASES (Rust, proptest) and SMEST_HYPOTHESIS_EXAMPLES (Python).
export SMEST_CASES ?=
export SMEST_HYPOTHESIS_EXAMPLES ?=

.PHONY: demo test deep venv install dev rust-checks python-checks benches bench clean

$(VENV)/.created:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip
	touch $@

venv: $(VENV)/.created

# Release build of the extension, installed into .venv (editable: python/ is on the path).
install: venv
	$(PIP) install --quiet "maturin>=1.9,<2" "numpy>=1.24" "matplotlib>=3.7"
	VIRTUAL_ENV=$(abspath $(VENV)) $(VENV)/bin/maturin develop --release --quiet
	$(PY) -c "import smest; print('smest', smest.__version__, 'installed in', '$(VENV)')"

dev: install
	$(PIP) install --quiet "pytest>=8" "hypothesis>=6.100" "mypy>=1.10" "ruff>=0.5" "scipy>=1.11"

demo: install
	$(VENV)/bin/smest demo --out $(OUT)

rust-checks:
	cargo fmt --all --check
	cargo clippy --workspace --all-targets -- -D warnings
	cargo test --workspace --profile gate
	cargo bench --workspace --no-run

python-checks: dev
	$(VENV)/bin/ruff check python tests benches
	$(VENV)/bin/ruff format --check python tests benches
	$(PY) -m mypy.stubtest smest._core
	$(PY) -m mypy python/smest
	$(PY) -m pytest -q

test: rust-checks python-checks

# The deep property run (not part of the gate): 10^6 base cases, costly properties at full size
# (hours on two cores; see README "Tests and property-test depth").
deep:
	SMEST_CASES=1000000 cargo test -p smest-core --profile gate --no-fail-fast -- --test-threads=1

# Full criterion run and the Python-level benchmark (not part of the gate).
bench: install
	cargo bench -p smest-core
	$(PY) benches/python_filter.py

clean:
	rm -rf $(VENV) target $(OUT)
