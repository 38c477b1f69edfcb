# `make demo` and `make test` do all set-up themselves (system libraries,
# virtual environment) on a fresh Debian/Ubuntu machine with Python 3.11.
VENV ?= .venv
STAMP := $(VENV)/.o3dbody-installed
DEMO ?= data/demo/scan.ply

.PHONY: demo test bench setup clean

$(STAMP): pyproject.toml tools/bootstrap.sh
	VENV=$(VENV) bash tools/bootstrap.sh

setup: $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/o3dbody run $(DEMO) --out out/demo
	@echo "outputs in $(CURDIR)/out/demo/: body.json measurements.csv sweep.ply wireframe.ply skeleton.ply clean.ply body.glb skeleton.bvh structure.npz"

# pytest exits 5 when it collects nothing: that is a failure too.
test: $(STAMP)
	@$(VENV)/bin/python -m pytest -q -p no:cacheprovider; rc=$$?; \
	if [ $$rc = 5 ]; then echo "no tests were collected" >&2; exit 1; fi; exit $$rc

# Speed, memory and quality figures (minutes; not part of the tests).
bench: $(STAMP)
	$(VENV)/bin/python -m benchmarks.bench_intake
	$(VENV)/bin/python -m benchmarks.bench_slicing
	$(VENV)/bin/python -m benchmarks.bench_synthetic
	$(VENV)/bin/python -m benchmarks.bench_sweep
	$(VENV)/bin/python -m benchmarks.bench_wireframe
	$(VENV)/bin/python -m benchmarks.bench_run
	$(VENV)/bin/python -m benchmarks.bench_poisson
	$(VENV)/bin/python -m benchmarks.bench_determinism
	$(VENV)/bin/python -m benchmarks.bench_realscans --set all --seeds 1
	$(VENV)/bin/python -m benchmarks.bench_measure --set all --jobs 2
	$(VENV)/bin/python -m benchmarks.bench_measure_stage
	$(VENV)/bin/python -m benchmarks.bench_deform
	$(VENV)/bin/python -m benchmarks.bench_pose
	$(VENV)/bin/python -m benchmarks.bench_batch --n 40 --jobs 2
	$(VENV)/bin/python -m tools.evaluate --bodies all --scans 2

clean:
	rm -rf out .pytest_cache
