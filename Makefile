# Every target creates .venv and installs the project into it on first use (or when pyproject.toml or
# constraints.txt changes), at the exact releases of constraints.txt.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
INSTALLED := $(VENV)/.installed
# The editable install is strict: build/__editable__.*/ holds a link per module, so that static tools (ruff,
# import-linter) see one package. A module added or removed, or the link tree deleted, means installing again.
# (So setuptools' banner on every strict install, 'Editable installation... do not remove this directory', is
# silenced: the rule below installs again when it is removed.)
MODULES := $(VENV)/.modules
MODULE_FILES := $(sort $(wildcard cli/*.py cli/commands/*.py base/*.py derivation/*.py generated/*.py validation/*.py validation/*/*.py \
	validation/*/data/*.csv reports/*.py bench/*.py))
$(shell mkdir -p $(VENV) && echo '$(MODULE_FILES)' | cmp -s - $(MODULES) || echo '$(MODULE_FILES)' > $(MODULES))
LINK_TREE := $(wildcard build/__editable__.mrptmd-*)
# Earthquake records are read in place, never copied: MRPTMD_RECORDS, else ../shared/records when present, else
# build/records (where `mrptmd records fetch` writes when there is no ../shared).
RECORDS ?= $(or $(MRPTMD_RECORDS),$(wildcard ../shared/records),$(wildcard build/records))

.PHONY: validate derive test lint bench docs clean FORCE

$(INSTALLED): pyproject.toml constraints.txt $(MODULES) $(if $(LINK_TREE),,FORCE)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	PYTHONWARNINGS='ignore:Editable installation' \
		$(BIN)/python -m pip install --quiet -c constraints.txt -e '.[dev,docs]' --config-settings editable_mode=strict
	touch $@

validate: $(INSTALLED)
	@$(BIN)/mrptmd derive --check || $(BIN)/mrptmd derive
	$(BIN)/mrptmd validate $(if $(RECORDS),--records $(RECORDS))

derive: $(INSTALLED)
	$(BIN)/mrptmd derive

# Python's default of caching bytecode, even where the environment turns it off: otherwise every run compiles the
# project and its tests again (pytest's assertion rewriting included), several seconds of the suite.
test: $(INSTALLED)
	PYTHONDONTWRITEBYTECODE= $(BIN)/python -m pytest

# The manual into build/docs (index.html): the API reference, the gallery executed at its small size; every Sphinx
# warning is an error.
docs: $(INSTALLED)
	$(BIN)/sphinx-build -W --keep-going -q -b html docs build/docs
	@echo "docs: build/docs/index.html"

# Then the example design search whole, as a user runs it (make test runs it made smaller: tests/conftest.py).
bench: $(INSTALLED)
	@$(BIN)/mrptmd derive --check || $(BIN)/mrptmd derive
	$(BIN)/mrptmd bench $(if $(RECORDS),--records $(RECORDS))
	$(BIN)/mrptmd design --config examples/design.toml --out build/bench/example-design --workers 2 --fresh

lint: $(INSTALLED)
	$(BIN)/ruff check .
	$(BIN)/lint-imports

clean:
	rm -rf $(VENV) build .pytest_cache .ruff_cache
