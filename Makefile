# Build, test and lint entry points for compliant.

PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
PYTEST_ARGS ?=
# Lint only the source trees that exist (bench/ may be absent in a fresh clone).
LINT_PATHS := $(wildcard src tests bench docs/regenerate.py)

.PHONY: venv test demo lint docs bench clean

# Create the virtual environment if it does not exist yet.
$(VPY):
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --upgrade pip

# (Re)install the package and pinned dependencies whenever the metadata or lock changes.
$(STAMP): $(VPY) pyproject.toml constraints.txt
	$(VPY) -m pip install -c constraints.txt -e ".[dev,docs]"
	touch $@

$(VENV): $(STAMP)

venv: $(STAMP)

test: $(STAMP)
	MPLBACKEND=Agg $(VPY) -m pytest $(PYTEST_ARGS)

demo: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/compliant reproduce kazerooni --out out
	MPLBACKEND=Agg $(VENV)/bin/compliant reproduce amplification --out out
	rm -rf out/study out/schedule
	MPLBACKEND=Agg $(VENV)/bin/compliant study run studies/demo.toml --out out/study
	MPLBACKEND=Agg $(VENV)/bin/compliant study schedule out/study --out out/schedule
	MPLBACKEND=Agg $(VENV)/bin/compliant simulate report --out out
	$(VENV)/bin/compliant report --out out

lint: $(STAMP)
	$(VENV)/bin/ruff check $(LINT_PATHS)
	$(VENV)/bin/ruff format --check $(LINT_PATHS)

# The documentation site (mkdocs-material, API reference from the docstrings) into site/.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(VENV)/bin/mkdocs build --strict --site-dir site

bench: $(STAMP)
	@set -e; found=0; \
	for f in bench/bench_*.py; do \
		[ -e "$$f" ] || continue; \
		found=1; \
		echo "== $$f"; \
		MPLBACKEND=Agg $(VPY) "$$f"; \
	done; \
	if [ "$$found" -eq 0 ]; then echo "no bench/bench_*.py files found"; fi

clean:
	rm -rf $(VENV) out site build dist .pytest_cache .ruff_cache .hypothesis
	find . -name '__pycache__' -type d -prune -exec rm -rf {} +
	find . -name '*.egg-info' -type d -prune -exec rm -rf {} +
