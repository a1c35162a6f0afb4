# `make lint`: ruff over the Python of host/, tools/ and tests/, with the
# configuration of host/pyproject.toml ([tool.ruff]; --config, as tools/ and
# tests/ lie outside host/).  ruff comes with the package's test extra, so
# the .venv that `make setup` makes has it.  Part of `make test`, and of
# `make check` (check-py runs it over the .venv there is, installing nothing).
.PHONY: lint
TEST_EXTRA += lint
RUFF_CHECK := $(VENV)/bin/ruff check --config host/pyproject.toml host tools tests
lint: $(STAMP)
	$(RUFF_CHECK)
