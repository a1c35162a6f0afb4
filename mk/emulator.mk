# The emulator's world (host/csrc/world.c): its threads under
# ThreadSanitizer.
#
#   make ctest-emulator    tests/c/test_world_threads.c (the same bytes on
#                          1, 2, 3 and 5 threads) under ThreadSanitizer, so
#                          that a race in the world's step fails the test
#                          even where the bytes happen to agree (make
#                          ctest runs it under ASan/UBSan; in make test,
#                          with shorter stretches)

EMU_TSAN_TEST := build/tsan/test_world_threads
# what world.c links: the whole C core, as the C unit tests link it (the
# core, the logger's black box, the floor's physics over the navigation)
EMU_TSAN_SRC  := $(C_SOURCES)
HAVE_TSAN      = $(shell echo 'int main(void){return 0;}' | \
                   $(CC) -fsanitize=thread -x c - -o /dev/null 2>/dev/null && echo yes)

$(EMU_TSAN_TEST): tests/c/test_world_threads.c tests/c/check.h $(EMU_TSAN_SRC) $(C_HEADERS)
	@mkdir -p $(@D)
	$(CC) $(CTEST_FLAGS) -fsanitize=thread \
	    -DSW_ROUNDS=8 -o $@ $< $(EMU_TSAN_SRC) -lm -pthread

.PHONY: ctest-emulator
ifeq ($(HAVE_TSAN),yes)
ctest-emulator: $(EMU_TSAN_TEST)
	@echo "== $< (ThreadSanitizer)"; $<
else
ctest-emulator:
	$(call SKIP,the emulator's threads under ThreadSanitizer,libtsan2)
endif
TEST_EXTRA += ctest-emulator
