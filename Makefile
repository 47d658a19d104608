# Two commands on a fresh clone:  make demo   |   make test      (and make lint)
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test lint fmus bench clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e ".[dev]"
	touch $(STAMP)

fmus: $(STAMP)
	$(BIN)/cosim build-fmus

demo: fmus
	$(BIN)/cosim run scenarios/paper_numerical.yaml

test: fmus
	$(BIN)/python -m pytest -q

# ruff (lint rules, then the format check) on the code, mypy on the core; see pyproject.toml
lint: $(STAMP)
	$(BIN)/ruff check cosim tests benchmarks
	$(BIN)/mypy
	$(BIN)/ruff format --check cosim tests benchmarks

bench: fmus
	$(BIN)/python benchmarks/overhead.py
	$(BIN)/python benchmarks/plant.py
	$(BIN)/python benchmarks/model_exchange.py

clean:
	rm -rf $(VENV) results build
