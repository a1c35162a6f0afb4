# The C sources' own checks, with no build (part of make check and make test).
#
#   make lint-c    every C file of firmware/ and host/csrc formatted as
#                  .clang-format says (clang-format --dry-run -Werror: the
#                  first lines that differ, with their file; generated
#                  headers are their generator's), and no
#                  allocator call anywhere in firmware/ (the core and the
#                  robot never allocate)
#   make format    rewrites those files as clang-format lays them out
#                  (whitespace only; run it before committing C)
#
# clang-format's layout changes between its major versions: the check runs
# with LINT_CF_VERSION (Debian 12's clang-format), and says it is skipped
# with another.

CLANG_FORMAT    ?= clang-format
LINT_CF_VERSION := 14
# (a generated header, marked GENERATED, is laid out by its generator)
LINT_C_FILES     = $(shell find firmware host/csrc -name '*.[ch]' | sort | xargs grep -L GENERATED)
LINT_CF_OK       = $(shell $(CLANG_FORMAT) --version 2>/dev/null | grep -q 'version $(LINT_CF_VERSION)\.' && echo yes)
# calls the firmware must never make
LINT_ALLOC_RE   := \b(malloc|calloc|realloc|free|alloca|sbrk)[[:space:]]*\(

.PHONY: lint-c lint-c-format lint-c-alloc format
lint-c: lint-c-format lint-c-alloc

lint-c-alloc:
	@if grep -rnE '$(LINT_ALLOC_RE)' --include='*.c' --include='*.h' firmware; then \
	    echo "lint-c: the firmware allocates (above)"; exit 1; fi

ifeq ($(LINT_CF_OK),yes)
lint-c-format:
	@mkdir -p build; $(CLANG_FORMAT) --dry-run -Werror $(LINT_C_FILES) 2>&1 | head -40 > build/.lint-c.log; \
	if [ -s build/.lint-c.log ]; then cat build/.lint-c.log; \
	    echo "lint-c: not as .clang-format lays it out (make format rewrites it)"; exit 1; fi; \
	echo "lint-c: $(words $(LINT_C_FILES)) C files formatted, no allocation in firmware/"

format:
	@$(CLANG_FORMAT) -i $(LINT_C_FILES)
else
lint-c-format format:
	$(call SKIP,the C format check,clang-format: version $(LINT_CF_VERSION))
endif

TEST_EXTRA += lint-c
