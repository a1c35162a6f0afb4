"""What the tests share, one module a job: running the command line
(clirun), building what a test needs (build_needs, qemu_needs), peers and
servers in threads (threadserver, flashpeers, logutil's log server), the
boot loaders' hosts (keyed_hosts, ronehost, tpboot_wire), firmware nodes
wired by hand (fwworld), graphs (graphgen) and the protocol description
read back (protocol_check).  The fixtures several test files use are in
tests/conftest.py.  The reference models a test compares with
(tests/reference.py, replay_reference.py, ed25519_ref.py, spec_examples.py)
stay beside the tests: tools/ runs them too."""
import os

#: the repository
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
