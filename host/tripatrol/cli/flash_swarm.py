"""`tripatrol flash IMAGE --swarm`: re-flash a whole swarm over the radio,
emulated (--emulate --env E) or through a gateway robot (--port URL).  The
command line only: its options, their checks, and the report printed; the
session engine, and what "verified" and "complete" mean, are
tripatrol.reflash.session's."""
from __future__ import annotations

import sys

from .. import argtypes
from ..env import resolve
from ..errors import TripatrolError
from ..reflash import session
from ..reflash.session import PORT_LOSS_HINT
from . import flash_ronebl
from ._output import print_fields, print_json
from .flash_swarm_types import burst, fault, id_range, loss

EPILOG = ("verified: the robot's own VERIFIED report for this image, heard in the gateway's roll call; "
          "complete: every robot verified and the transfer ended. Exit status: 0 complete; 2 bad input "
          "(nothing sent); 4 incomplete (the robots that did not verify are named, and why). --json: "
          "\"ok\" is \"complete\".")
SCHEMES = ("rlnc", "resend")
#: the options of the serial flash that mean nothing to a radio re-flash
SERIAL_ONLY = (("protocol", "--protocol"), ("verify", "--verify"), ("no_run", "--no-run"),
               ("data_size", "--data-size"), ("autobaud", "--autobaud"))



def add_options(p) -> None:
    """The --swarm options of `tripatrol flash` (--key only if the serial
    flash has not defined it already: both paths sign with it)."""
    g = p.add_argument_group("swarm re-flash over the radio (--swarm)")
    g.add_argument("--swarm", action="store_true",
                   help="re-flash every robot of a swarm over the radio from one gateway "
                        "(with --emulate --env E, or --port URL: a gateway robot on serial)")
    g.add_argument("--emulate", action="store_true",
                   help="--swarm: the swarm is the emulated world of --env")
    g.add_argument("--env", metavar="NAME|FILE",
                   help="--emulate: its mapping robots (one per vertex) and --robots patrollers receive")
    g.add_argument("--robots", type=argtypes.positive_int, metavar="R",
                   help="--emulate: patrollers besides the mapping robots (default 1); --port: the "
                        "robots expected to answer (default: any)")
    g.add_argument("--loss", type=loss, metavar="P",
                   help="--emulate: probability that a robot misses a packet, in [0, 1) (default 0); "
                        f"--port: the gateway's loss estimate (default {PORT_LOSS_HINT:g})")
    g.add_argument("--burst", type=burst, metavar="P_ENTER,P_LEAVE,LOSS_BAD",
                   help="--emulate: Gilbert-Elliott bursts per robot: each packet it enters the bad "
                        "state with P_ENTER, leaves it with P_LEAVE; it loses --loss while good, "
                        "LOSS_BAD while bad")
    g.add_argument("--seed", type=argtypes.seed, default=0, help="seed of the radio and faults (default 0)")
    g.add_argument("--scheme", choices=SCHEMES, default="rlnc",
                   help="rlnc: coded repairs (the robots' engine, default); resend: repair by "
                        "resending each lost packet with perfect requests (the baseline)")
    g.add_argument("--fault", type=fault, action="append", default=[], metavar="FAULT",
                   help="repeatable: die:ROBOT@ROUND, reboot:ROBOT@ROUND, late:ROBOT@ROUND (joins "
                        "then), forge@ROUND (forged announces), junk@ROUND (random data), "
                        "tamper@ROUND (a data packet with changed bytes), second@ROUND (a newer "
                        "image announced then); robots are numbered mapping robots first, then patrollers")
    g.add_argument("--running-version", type=argtypes.c_int("uint32_t"), default=0, metavar="N",
                   help="--emulate: the image version the robots run (default 0)")
    g.add_argument("--via", choices=("gateway", "ronebl"), default="gateway",
                   help="gateway: tripatrol's coded re-flash (default); ronebl: the r-one's own loader's "
                        "radio programming, from the robot on --port (XMODEMed first) or, with "
                        "--emulate, in an emulated swarm")
    g.add_argument("--subnet", type=argtypes.c_int("uint8_t"), metavar="S",
                   help="--via ronebl: the radio subnet (0..3) typed into ronebl's dialogue (default: "
                        "its own default, the robot's subnet)")
    g.add_argument("--ids", type=id_range, metavar="A-B",
                   help="--via ronebl: the robot ids ronebl queries (default: ronebl's 1-255 through "
                        "--port, the swarm's ids with --emulate)")
    g.add_argument("--old", metavar="IMAGE",
                   help="--via ronebl --emulate: what the robots' flash holds (default: an older build "
                        "of IMAGE, every byte different)")
    if "--key" not in p._option_string_actions:
        g.add_argument("--key", metavar="KEYFILE",
                       help="sign the image with this private key (--swarm --emulate without it and an "
                            "unsigned image: a throwaway key)")
    if "--pubkey" not in p._option_string_actions:
        g.add_argument("--pubkey", metavar="FILE[,FILE]",
                       help="--emulate: the public keys the robots' loaders hold (default: the signer's)")


def check_args(args) -> None:
    """One line for every combination that cannot work."""
    ronebl_only = [o for o, v in (("--subnet", args.subnet is not None), ("--ids", args.ids),
                                  ("--old", args.old)) if v]
    if not args.swarm:
        given = [o for o, v in (("--emulate", args.emulate), ("--env", args.env),
                                ("--via ronebl", args.via == "ronebl")) if v] + ronebl_only
        if given:
            raise TripatrolError(f"{' and '.join(given)} go with --swarm")
        return
    if args.via != "ronebl" and ronebl_only:
        raise TripatrolError(f"{', '.join(ronebl_only)}: options of --via ronebl")
    if args.subnet is not None and args.subnet > 3:
        raise TripatrolError(f"--subnet {args.subnet}: ronebl's subnets are 0..3")
    if args.via == "ronebl" and args.old and not args.emulate:
        raise TripatrolError("--old: the emulated robots' image (--emulate); robots on the air hold their own")
    bad = [opt for name, opt in SERIAL_ONLY if getattr(args, name, None)]
    if bad:
        raise TripatrolError(f"{', '.join(bad)}: an option of the serial flash, not of --swarm")
    if args.emulate and args.port:
        raise TripatrolError("--swarm takes --emulate or --port URL, not both")
    if not args.emulate and not args.port:
        raise TripatrolError("--swarm needs --emulate --env E (an emulated swarm) or --port URL "
                             "(a gateway robot on serial)")
    if args.emulate and args.env is None:
        raise TripatrolError("--swarm --emulate needs --env NAME|FILE")


def run(args) -> int:
    check_args(args)
    if args.via == "ronebl":
        return flash_ronebl.run(args)
    if args.port:
        outcome = session.run_port(args)
    else:
        outcome = session.run_emulated(args, resolve(args.env))
    if args.json:
        print_json(outcome.json)
    else:
        print_fields(outcome.fields)
        sys.stdout.flush()
    if outcome.error is not None:
        print(f"tripatrol: error: {outcome.error}", file=sys.stderr)
    return outcome.status
