"""Numbers out of range of the C type they feed, non-finite floats, and
JSON nested deeper than Python reads: one line, exit 2, never a traceback."""
import argparse

import pytest

from helpers.clirun import run_main
from tripatrol import argtypes
from tripatrol._core import ffi, lib
from tripatrol.sim import emulator
from tripatrol.sim.emulator import ASYNC_SLOTS


def one_line(ran):
    """ran (clirun.run_main) failed as bad input: exit 2, one error line; its lines."""
    err = ran.err.strip().splitlines()
    assert ran.code == 2, err
    assert len(err) == 1 and "error:" in err[0] and "Traceback" not in err[0], err
    return err


# ---- the types --------------------------------------------------------------------

def test_limits_come_from_the_c():
    assert argtypes.c_limits("int64_t") == (-2 ** 63, 2 ** 63 - 1)
    assert argtypes.c_limits("uint64_t") == (0, 2 ** 64 - 1)
    assert argtypes.c_limits("int32_t") == (-2 ** 31, 2 ** 31 - 1)
    assert argtypes.c_limits(ffi.typeof(lib.tp_kernel_run).args[1].cname)[1] == 2 ** 63 - 1


@pytest.mark.parametrize("parse,good,bad", [
    (argtypes.positive_int, ["1", str(2 ** 63 - 1)], ["0", str(2 ** 63), "10000000000000000000", "x"]),
    (argtypes.integer, ["-5", str(-2 ** 63)], [str(2 ** 63), str(-2 ** 63 - 1)]),
    (argtypes.nonnegative_int, ["0"], ["-1", str(2 ** 63)]),
    (argtypes.seed, ["0", str(2 ** 64 - 1)], ["-1", str(2 ** 64), "18446744073709551617"]),
    (emulator.move_rounds, ["1", str((2 ** 31 - 1) // ASYNC_SLOTS)],
     ["0", "4294967297", str((2 ** 31 - 1) // ASYNC_SLOTS + 1)]),
    (argtypes.positive_float, ["0.5", "1e300"], ["0", "-1", "inf", "-inf", "nan", "x"]),
    (argtypes.nonnegative_float, ["0", "2.5"], ["-0.1", "inf", "nan"]),
    (argtypes.probability, ["0", "1"], ["nan", "inf", "1.1"]),
    (argtypes.round_ms, ["1", "500", "65535"], ["inf", "nan", "0", "0.5", "65536", "1e300"]),
    (argtypes.window, ["0:10"], [f"0:{2 ** 63}"]),
    (argtypes.int_list, ["0,1"], [f"0,{2 ** 63}"]),
    (argtypes.add_event, ["5:1"], [f"{2 ** 63}:1", f"5:{2 ** 31}"]),
    (argtypes.kill_event, ["5:robot=3"], [f"5:robot={2 ** 31}", f"{2 ** 63}:robot=1"]),
])
def test_types_check_their_range(parse, good, bad):
    for text in good:
        parse(text)
    for text in bad:
        with pytest.raises(argparse.ArgumentTypeError):
            parse(text)


# ---- the command lines -----------------------------------------------------------------

SIM = ["sim", "--env", "paper193", "--policy", "lrv-v", "--robots", "1"]


@pytest.mark.parametrize("extra", [
    ["--steps", "10000000000000000000"],
    ["--steps", "100", "--sample-every", "9223372036854775808"],
    ["--steps", "9223372036854775807", "--sample-every", "1"],
    ["--steps", "100", "--window", "0:99999999999999999999"],
    ["--steps", "100", "--starts", "99999999999999999999"],
    ["--emulate", "--rounds", "10", "--realtime", "--round-ms", "inf"],
    ["--emulate", "--rounds", "10", "--speed", "nan"],
    ["--emulate", "--rounds", "10", "--loss", "nan"],
    ["--emulate", "--rounds", "10", "--seed", "18446744073709551617"],
])
def test_sim_numbers_out_of_range(extra, capsys):
    one_line(run_main(SIM + extra, capsys))


@pytest.mark.parametrize("extra", [
    ["--emulate", "--rounds", "10", "--move-rounds", "4294967297"],
    ["--emulate", "--rounds", "10", "--seed", "-1"],
    ["--emulate", "--rounds", "10", "--round-ms", "1e300", "--log-stream", "0=tcp:127.0.0.1:0"],
])
def test_sim_options_that_need_the_c_types(extra, capsys):
    """These pass once cli/sim.py uses emulator.move_rounds, argtypes.seed and
    argtypes.round_ms for --move-rounds, --seed and --round-ms."""
    one_line(run_main(SIM + extra, capsys))


@pytest.mark.parametrize("argv", [
    ["log", "synth", "3=tcp:127.0.0.1:0", "--seed", "-1"],
    ["log", "synth", "3=tcp:127.0.0.1:0", "--round-ms", "inf"],
    ["log", "synth", "3=tcp:127.0.0.1:0", "--wait", "nan"],
    ["log", "synth", "3=tcp:127.0.0.1:0", "--rounds", "99999999999999999999"],
    ["log", "capture", "--port", "loop://", "-o", "x.mcap", "--duration", "inf"],
    ["log", "capture", "--port", "loop://", "-o", "x.mcap", "--flush", "nan"],
    ["log", "capture", "--port", "loop://", "-o", "x.mcap", "--connect-wait", "inf"],
    ["log", "show", "x.mcap", "--robot", "99999999999999999999"],
    ["worstcase", "--policy", "lrv-v", "--triangles", "5", "--budget", "inf"],
    ["worstcase", "--policy", "lrv-v", "--triangles", "5", "--seed", "-1"],
    ["env", "build", "paper193", "--max-side", "nan"],
    ["env", "build", "paper193", "--min-angle", "inf"],
    ["env", "growth", "chain4", "--policy", "lrv-v", "--k", "1..2", "--window-factor", "inf"],
    ["env", "show", "paper193", "-o", "x.png", "--dpi", "99999999"],
])
def test_other_commands(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    one_line(run_main(argv, capsys))
    assert not (tmp_path / "x.mcap").exists() and not (tmp_path / "x.png").exists()


# ---- JSON nested too deep ------------------------------------------------------------------

@pytest.fixture
def deep(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text('{"adjacency": ' + "[" * 1000 + "]" * 1000 + ', "per_vertex_max_refresh": '
                    + "[" * 1000 + "]" * 1000 + "}")
    return str(path)


@pytest.mark.parametrize("argv", [
    ["sim", "--graph", "{deep}", "--policy", "lrv-v", "--robots", "1", "--steps", "10"],
    ["sim", "--env", "{deep}", "--policy", "lrv-v", "--robots", "1", "--steps", "10"],
    ["env", "info", "{deep}"],
    ["env", "build", "{deep}"],
    ["env", "show", "paper193", "--heat", "{deep}", "-o", "{tmp}/x.png"],
])
def test_json_nested_too_deep(argv, deep, tmp_path, capsys):
    """These pass once graph.py's _read_json (the one JSON reader of input
    files) turns RecursionError and ValueError into a TripatrolError."""
    argv = [a.format(deep=deep, tmp=tmp_path) for a in argv]
    err = one_line(run_main(argv, capsys))
    assert "deep.json" in err[0]
