# Every file made from protocol/*.json (tools/gen_protocol.py): the C
# headers (bootproto.h, proto_core.h, proto_records.h, proto_tether.h,
# protohash.h) and the cdef declarations Python reads them through
# (host/cdefs/0?-proto-*.cdef).  They are committed;
# tests/test_protocol_generated.py fails when one is stale.
#
#   make protocol         rewrite the ones that changed
#   make protocol-check   fail when one is stale (in make test)

.PHONY: protocol protocol-check
protocol:
	$(PYTHON) tools/gen_protocol.py

protocol-check:
	$(PYTHON) tools/gen_protocol.py --check

TEST_EXTRA += protocol-check
