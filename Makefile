# Two entry points for a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test install sample-data bench clean

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[test]"
	touch $(STAMP)

install: $(STAMP)

sample-data: $(STAMP)
	$(BIN)/python -m drillrig.datasets.sample_data --out sample_data --if-missing

demo: $(STAMP)
	$(BIN)/drillrig demo --out demo_output

# the suite on every core (pytest-xdist, a test file per worker), then the tests that pace a simulated
# cDAQ in real time on their own, where another worker's load cannot make them late
TEST_JOBS ?= auto
test: sample-data
	$(BIN)/python -m pytest -n $(TEST_JOBS) --dist loadfile -m "not realtime"
	$(BIN)/python -m pytest -m realtime

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do \
	  case $$b in *bench_diagnose_power.py) echo "$$b: hours; run it by hand (--reduced, --table)"; continue;; \
	    *bench_strength_coverage.py) echo "$$b: about an hour; run it by hand"; continue;; esac; \
	  $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) demo_output
