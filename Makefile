# Two entry points: `make demo` (the main job: the quick control benchmark) and `make test`; both set up .venv first.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint venv clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	# torch first, pinned: the CPU wheel; a bare `torch` would pull a multi-GB CUDA build
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e '.[agents,render,dev,fast]'
	touch $(STAMP)

venv: $(STAMP)

# the main job: the quick control benchmark (16 scenarios, every policy x action type), prints the tables
demo: $(STAMP)
	MPLBACKEND=Agg $(BIN)/lorentz-gym benchmark --quick

test: $(STAMP)
	MPLBACKEND=Agg SDL_VIDEODRIVER=dummy $(BIN)/python -m pytest -n 2 -q

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean:
	rm -rf $(VENV) build *.egg-info
