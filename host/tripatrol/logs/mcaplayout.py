"""The names a tripatrol MCAP log file is made of: its magic, its profile,
its topics and their encodings, the records' schema and the metadata
records (mcapio's docstring says what each holds).  A module of its own so
that the writers (mcapio, chunkfile) and both readers (mcapio's, mcapraw's)
take them from one place."""

#: the bytes every MCAP file starts and ends with (the MCAP spec)
MAGIC = b"\x89MCAP0\r\n"
PROFILE = "tripatrol"
RECORD_SCHEMA = "tripatrol.records"
RECORD_SCHEMA_ENCODING = "tripatrol-protocol/1"
RECORDS_TOPIC, RECORD_ENCODING = "/records", "tripatrol.record"

#: the metadata records: what captured the file (at its start), which run
#: it is of (next, when the recorder says), its summary (at a clean end)
CAPTURE_METADATA, RUN_METADATA, SUMMARY_METADATA = "tripatrol.capture", "tripatrol.run", "tripatrol.summary"
#: the channels besides /records: (topic, the title of its JSON schema)
END_TOPIC, STATUS_TOPIC = ("/capture/end", "tripatrol.end"), ("/capture/status", "tripatrol.status")
