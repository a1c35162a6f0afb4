# The replay regression corpus (tests/replay/): tests/test_replay_corpus.py
# replays it in `make test`; `make replay-bless` re-records it on purpose
# with the current core and rewrites tests/replay/SUMMARY.txt.
.PHONY: replay-bless
replay-bless: $(STAMP) qemu-image
	$(PY) tools/replay_bless.py
