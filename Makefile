# Two commands on a fresh machine: `make demo` (the main job on the simulated robot)
# and `make test`. Both create .venv and install the toolkit with every extra.
PYTHON ?= python3.11
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: demo test lint bench clean

$(STAMP): pyproject.toml
	@command -v $(PYTHON) >/dev/null || { echo "need Python 3.11 ($(PYTHON)); set PYTHON=..." >&2; exit 1; }
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e ".[dev]"
	@touch $@

# A short simulated collection into datasets/demo (replaced on each run), its check, then
# the CPU-feasible models trained and evaluated on it into runs/demo (report: runs/demo/table.md).
demo: $(STAMP)
	rm -rf datasets/demo runs/demo
	$(VENV)/bin/al5d-collect --sim --episodes 8 --episode-seconds 5 --cameras side,front --name demo
	$(VENV)/bin/al5d-datasets verify datasets/demo
	$(VENV)/bin/al5d-train --data datasets/demo --camera side --models conv-vae-128,aruco-128,effnet-lite0-128 \
	  --epochs 10 --out runs/demo

test: $(STAMP)
	@$(PY) -m pytest; rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "pytest collected no tests: that is a failure" >&2; fi; exit $$rc

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

bench: $(STAMP)
	$(PY) benchmarks/stream_emulator.py
	$(PY) benchmarks/collect_bench.py
	$(PY) benchmarks/train_bench.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .ruff_cache .hypothesis
