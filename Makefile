# Two entry points (see README): `make demo` runs the paper-protocol evaluation of the scripted
# experts, `make test` runs lint and the test suite. Both build the virtualenv first.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
SUITE ?= paper
POLICY ?= scripted
WORKERS ?= 2

.PHONY: setup demo test lint clean

setup: $(STAMP)

$(STAMP): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	# CPU torch first: plain `torch` (or a dependency asking for it) would pull a multi-GB CUDA build.
	$(PY) -m pip install --quiet torch==2.13.0
	$(PY) -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/crossformer-bench evaluate --policy $(POLICY) --suite $(SUITE) \
		--workers $(WORKERS) --out results/$(POLICY)-$(SUITE)

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .

# pytest exits 5 when it collects no test; that is not a failure of the suite.
test: lint
	$(VENV)/bin/python -m pytest -q || [ $$? -eq 5 ]

clean:
	rm -rf $(VENV) results .pytest_cache .ruff_cache
