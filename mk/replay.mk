# The replay regression corpus (tests/replay/): tests/test_replay_corpus.py
# replays it in `make test`; `make replay-bless` re-records it on purpose
# with the current core and rewrites tests/replay/SUMMARY.txt.
.PHONY: replay-bless
replay-bless: $(STAMP) qemu-image
	$(PY) tools/replay_bless.py

# A libFuzzer target (mk/firmware.mk runs every FUZZ_TARGETS in fuzz-short,
# fuzz-long, fuzz-merge): what a log file's bytes meet in C before Python,
# the MCAP chunk walk and a robot's tape built and replayed
# (tests/fuzz/fuzz_tape.c).
FUZZ_TARGETS  += tape
FUZZ_OPTS_tape := -max_len=4096
build/fuzz/fuzz_tape: tests/fuzz/fuzz_tape.c host/csrc/tape.c host/csrc/mcapwalk.c host/csrc/replay.c \
                      host/csrc/snapdec.c $(FUZZ_LOG_SRC) $(FW_CORE_SRC) \
                      $(FW_HEADERS) $(FUZZ_HOST_H)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_FLAGS) -o $@ tests/fuzz/fuzz_tape.c host/csrc/tape.c host/csrc/mcapwalk.c \
	    host/csrc/replay.c host/csrc/snapdec.c $(FUZZ_LOG_SRC) $(FW_CORE_SRC)
