# The same checks as `make lint`, with the same arguments, run by the tools `make` installed in
# .venv/ (local hooks: pre-commit downloads no other ruff or mypy). Once per clone:
#   pip install pre-commit && pre-commit install        (or run them all: pre-commit run -a)
# Each hook checks the whole tree, as `make lint` does, when a file it covers is staged.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check cosim tests benchmarks
        entry: .venv/bin/ruff check cosim tests benchmarks
        language: system
        pass_filenames: false
        files: ^((cosim|tests|benchmarks)/.*\.py|pyproject\.toml)$
      - id: mypy
        name: mypy (files and settings from pyproject.toml)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        files: ^(cosim/.*\.py|pyproject\.toml)$
      - id: ruff-format
        name: ruff format --check cosim tests benchmarks
        entry: .venv/bin/ruff format --check cosim tests benchmarks
        language: system
        pass_filenames: false
        files: ^((cosim|tests|benchmarks)/.*\.py|pyproject\.toml)$
