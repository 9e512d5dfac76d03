# Every target creates .venv and installs the project into it on first use (or when pyproject.toml changes).
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
INSTALLED := $(VENV)/.installed
# Earthquake records are read in place, never copied: MRPTMD_RECORDS, else ../shared/records when present.
RECORDS ?= $(or $(MRPTMD_RECORDS),$(wildcard ../shared/records))

.PHONY: validate derive test lint bench clean

$(INSTALLED): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[dev]'
	touch $@

validate: $(INSTALLED)
	@$(BIN)/mrptmd derive --check || $(BIN)/mrptmd derive
	$(BIN)/mrptmd validate $(if $(RECORDS),--records $(RECORDS))

derive: $(INSTALLED)
	$(BIN)/mrptmd derive

test: $(INSTALLED)
	$(BIN)/python -m pytest

bench: $(INSTALLED)
	@$(BIN)/mrptmd derive --check || $(BIN)/mrptmd derive
	$(BIN)/mrptmd bench $(if $(RECORDS),--records $(RECORDS))

lint: $(INSTALLED)
	$(BIN)/ruff check .

clean:
	rm -rf $(VENV) build .pytest_cache .ruff_cache
