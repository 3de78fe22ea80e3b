# Two entry points (see README): `make demo` runs the paper-protocol evaluation of the scripted
# experts, `make test` runs lint and the test suite. Both build the virtualenv first.
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
SUITE ?= paper
POLICY ?= scripted
WORKERS ?= 2

.PHONY: setup demo test lint docs tables report clean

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

# The paper's comparison from the board's evaluation runs (leaderboard/report/), a column each.
RUNS := leaderboard/runs
report: $(STAMP)
	$(VENV)/bin/crossformer-bench report "CrossFormer=$(RUNS)/crossformer-cpu-extended" \
		"Single-Robot=$(RUNS)/single-robot-nav-extended,$(RUNS)/single-robot-go1-extended,$(RUNS)/single-robot-aloha-extended,$(RUNS)/single-robot-widowx-extended,$(RUNS)/single-robot-franka-extended" \
		"Best Prior=$(RUNS)/vint-cpu-extended,$(RUNS)/act-cpu-extended,$(RUNS)/octo-small-widowx-extended,$(RUNS)/octo-small-franka-extended" \
		"ViNT, own localizer=$(RUNS)/vint-cpu-localizer-extended" \
		"ACT, per task=$(RUNS)/act-uncap-extended" \
		"Yang et al.=$(RUNS)/aligned-cpu-extended" \
		"Conv BC=$(RUNS)/convbc-aloha-extended,$(RUNS)/convbc-widowx-extended,$(RUNS)/convbc-franka-extended" \
		--out leaderboard/report

# The generated tables (README.md, docs/) from the spec and the board, then the docs site into
# site/; a broken link fails (tests/test_docs.py builds it too).
tables: $(STAMP)
	$(PY) docs/scripts/readme_tables.py

docs: tables
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict

clean:
	rm -rf $(VENV) results site .pytest_cache .ruff_cache
