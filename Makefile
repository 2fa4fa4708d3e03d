# Two commands on a fresh machine: `make bench` (main job) and `make test`.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= runs/quick
JOBS   ?= 2

.PHONY: bench demo test test-quick lint clean venv

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test,ray]'
	# bytecode for the in-tree sources: a start-up cost of every command otherwise (and
	# PYTHONDONTWRITEBYTECODE machines would pay it on every run)
	$(BIN)/python -m compileall -q kb tabletop learner feedback
	touch $(STAMP)

# a second `make bench` starts afresh: the runner refuses a folder that holds results without --resume,
# so the previous sweep is kept as $(OUT).prev (an older .prev removed), under the sweep's lock
# (tabletop/bench/aside.py: a sweep still writing there is refused, never moved)
bench: $(STAMP)
	@$(BIN)/python -m tabletop.bench.aside '$(OUT)'
	$(BIN)/tabletop bench --suite quick --jobs $(JOBS) --out $(OUT)

demo: $(STAMP)
	$(BIN)/tabletop demo --out runs/demo

test: $(STAMP)
	MUJOCO_GL=$${MUJOCO_GL:-egl} $(BIN)/python -m pytest -n $(JOBS) -q

test-quick: $(STAMP)
	$(BIN)/python -m pytest -q -m "not physics and not slow"

lint: $(STAMP)
	$(BIN)/ruff check kb feedback learner tabletop tests benchmarks examples

clean:
	rm -rf $(VENV) runs .pytest_cache
