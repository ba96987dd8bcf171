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
	rm -rf build/mypy && mkdir -p build/mypy/smembed && cp smembed/*.py build/mypy/smembed/
	for p in envs agents embedding benchmarks; do ln -s ../../../$$p build/mypy/smembed/$$p; done
	$(PY) -m mypy

check: lint type test
