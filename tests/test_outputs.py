"""Every command that writes a file refuses one that exists unless told
--force (one line, exit 2, the old file untouched), and replaces it when
told; a symbolic link at the output is replaced, never followed.  One test
per writing command (COMMANDS), and tripatrol.outputs itself."""
from __future__ import annotations

import os
import shutil

import pytest

from tripatrol import outputs
from tripatrol.cli import main
from tripatrol.errors import TripatrolError

HERE = os.path.dirname(os.path.abspath(__file__))
CORPUS = os.path.join(HERE, "replay", "hardware16-lfv-e")
OLD = b"an old file nobody said to replace\n"


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """The files the commands read: an image, a key, a log, a sweep's spec and results."""
    from test_image import LM3S, image_bytes
    d = tmp_path_factory.mktemp("inputs")
    (d / "img.bin").write_bytes(image_bytes(LM3S, 0x400))
    from tripatrol.image import keyfile
    (d / "lab.key").write_bytes(keyfile.private_text(bytes(range(32))))
    from tripatrol.image import sign
    (d / "lab.key.pub").write_bytes(keyfile.public_text(sign.public_of(bytes(range(32)))))
    (d / "spec.toml").write_text('env = "hardware16"\npolicy = "lfv-e"\nrobots = 1\nsteps = 200\nseeds = 2\n')
    assert main(["sweep", str(d / "spec.toml"), "-o", str(d / "results.csv"), "--scheduler", "serial"]) == 0
    rec = d / "rec"
    rec.mkdir()
    shutil.copy(os.path.join(CORPUS, "robot-3.mcap"), rec / "robot-3.mcap")
    return d


def _argv(name: str, inp, out: str) -> list:
    i = str(inp)
    return {
        "image seal": ["image", "seal", f"{i}/img.bin", "--target", "tpboot-lm3s8962", "-o", out],
        "image sign": ["image", "sign", f"{i}/img.bin", "--target", "tpboot-lm3s8962", "--key",
                       f"{i}/lab.key", "-o", out],
        "image keygen": ["image", "keygen", "-o", out],
        "image keylist": ["image", "keylist", f"{i}/lab.key.pub", "--key", f"{i}/lab.key", "--seq", "1",
                          "-o", out],
        "env build": ["env", "build", "hardware16", "-o", out],
        "env show": ["env", "show", "hardware16", "-o", out],
        "env growth": ["env", "growth", "chain4", "--policy", "lfv-e", "--k", "1..2", "-o", out],
        "worstcase": ["worstcase", "--policy", "lfv-e", "--triangles", "4", "--budget", "5",
                      "--max-evals", "3", "-o", out],
        "replay -o": ["replay", CORPUS, "--env", "hardware16", "-o", out],
        "sweep plot": ["sweep", "plot", f"{i}/results.csv", "--x", "robots", "--y", "max_refresh", "-o", out],
        "log export": ["log", "export", f"{i}/rec/robot-3.mcap", "--csv", "-o", out],
        "log capture": ["log", "capture", "--port", "loop://", "--duration", "0.2", "--quiet", "-o", out],
        "sim --trace": ["sim", "--env", "hardware16", "--policy", "lfv-e", "--robots", "1", "--steps", "20",
                        "--trace", out],
    }[name]


EXT = {"image seal": ".bin", "image sign": ".bin", "image keygen": ".key", "env build": ".json",
       "image keylist": ".bin",
       "env show": ".png", "env growth": ".png", "worstcase": ".json", "replay -o": ".png",
       "sweep plot": ".png", "log export": ".csv", "log capture": ".mcap", "sim --trace": ".jsonl"}
COMMANDS = sorted(EXT)


def _refused(capsys, argv, *words) -> str:
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2 and "Traceback" not in err, (rc, err)
    lines = [x for x in err.splitlines() if not x.startswith("tripatrol: warning:")]
    assert len(lines) == 1 and lines[0].startswith("tripatrol: error: "), err
    for w in words:
        assert w in lines[0], (w, err)
    return lines[0]


@pytest.mark.parametrize("name", COMMANDS)
def test_an_existing_output_is_refused_without_force(tmp_path, capsys, inputs, name):
    out = tmp_path / f"out{EXT[name]}"
    out.write_bytes(OLD)
    _refused(capsys, _argv(name, inputs, str(out)), "exists", "--force")
    assert out.read_bytes() == OLD
    assert sorted(os.listdir(tmp_path)) == [out.name]  # nothing else written, no temporary file left
    rc = main(_argv(name, inputs, str(out)) + ["--force"])
    capsys.readouterr()
    assert rc == 0 and out.read_bytes() != OLD
    # (keygen writes the public key beside the private one)
    assert sorted(os.listdir(tmp_path)) == [out.name] + ([out.name + ".pub"] if name == "image keygen" else [])


@pytest.mark.parametrize("name", ["image seal", "env build", "log export", "log capture", "sim --trace"])
def test_force_replaces_a_link_never_its_target(tmp_path, capsys, inputs, name):
    target = tmp_path / "precious"
    target.write_bytes(OLD)
    link = tmp_path / f"out{EXT[name]}"
    link.symlink_to(target)
    _refused(capsys, _argv(name, inputs, str(link)), "exists")
    assert main(_argv(name, inputs, str(link)) + ["--force"]) == 0
    capsys.readouterr()
    assert target.read_bytes() == OLD and not link.is_symlink() and link.stat().st_size > 0


def test_sim_record_into_a_directory_of_recordings(tmp_path, capsys, inputs):
    rec = tmp_path / "rec"
    shutil.copytree(inputs / "rec", rec)
    other = rec / "notes.txt"
    other.write_text("kept\n")
    argv = ["sim", "--emulate", "--env", "hardware16", "--policy", "lfv-e", "--robots", "1",
            "--rounds", "30", "--move-rounds", "2", "--record", str(rec), "--record-robots", "2"]
    _refused(capsys, argv, "holds 1 recording(s) already (robot-3.mcap)", "--force")
    assert sorted(os.listdir(rec)) == ["notes.txt", "robot-3.mcap"]
    assert main(argv + ["--force"]) == 0
    capsys.readouterr()
    # the old run's files are gone, not mixed with the new run's; other files stay
    assert sorted(os.listdir(rec)) == ["notes.txt", "robot-2.mcap"]
    # an empty or missing directory needs no --force
    assert main(argv[:-4] + ["--record", str(tmp_path / "new"), "--record-robots", "2"]) == 0
    capsys.readouterr()


def test_sweep_refuses_an_existing_table(tmp_path, capsys, inputs):
    out = tmp_path / "r.csv"
    out.write_bytes(OLD)
    _refused(capsys, ["sweep", str(inputs / "spec.toml"), "-o", str(out), "--scheduler", "serial"],
             "exists", "--resume")
    assert out.read_bytes() == OLD
    _refused(capsys, ["sweep", str(inputs / "spec.toml"), "-o", str(out), "--force"], "--force go with")


def test_experiment_paper_refuses_a_directory_holding_a_report(tmp_path, capsys):
    d = tmp_path / "paper"
    d.mkdir()
    (d / "report.md").write_bytes(OLD)
    _refused(capsys, ["experiment", "paper", "--quick", "-o", str(d), "--scheduler", "serial"],
             "report.md exists", "--force")
    assert (d / "report.md").read_bytes() == OLD and sorted(os.listdir(d)) == ["report.md"]


def test_capture_can_log_refused_before_the_bus_opens(tmp_path, capsys):
    out = tmp_path / "raw.log"
    out.write_bytes(OLD)
    _refused(capsys, ["log", "capture", "--can", "virtual:x", "--can-log", str(out), "-o",
                      str(tmp_path / "c.mcap")], "--can-log", "exists")
    assert out.read_bytes() == OLD and not (tmp_path / "c.mcap").exists()


# ---- tripatrol.outputs ---------------------------------------------------------------------------
def test_write_is_atomic_and_no_clobber(tmp_path):
    p = tmp_path / "f"
    outputs.write(p, b"one", force=False)
    with pytest.raises(outputs.OutputExists, match="exists"):
        outputs.write(p, b"two", force=False)
    assert p.read_bytes() == b"one"
    outputs.write(p, b"two", mode=0o600)
    assert p.read_bytes() == b"two" and (p.stat().st_mode & 0o777) == 0o600
    with pytest.raises(TripatrolError, match="no such directory"):
        outputs.write(tmp_path / "no" / "f", b"x")
    with pytest.raises(TripatrolError, match="is a directory"):
        outputs.write(tmp_path, b"x")
    assert os.listdir(tmp_path) == ["f"]


def test_open_stream_never_follows_a_link(tmp_path):
    target = tmp_path / "t"
    target.write_bytes(OLD)
    link = tmp_path / "l"
    link.symlink_to(target)
    with pytest.raises(outputs.OutputExists):
        outputs.open_stream(link)
    with outputs.open_stream(link, force=True) as f:
        f.write(b"new")
    assert target.read_bytes() == OLD and link.read_bytes() == b"new" and not link.is_symlink()
