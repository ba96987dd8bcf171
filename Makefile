PY ?= .venv/bin/python

.PHONY: setup test lint format type check

setup:
	bash scripts/setup.sh test

test:
	$(PY) -m pytest -n 2

lint:
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) scripts/lint_imports.py

format:
	$(PY) -m ruff check --fix .
	$(PY) -m ruff format .

type:
	$(PY) -m mypy

check: lint type test
