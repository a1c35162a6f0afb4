"""tools/stack_usage.py on a small call graph written as GCC's
-fcallgraph-info=su files: main's deepest path, the deepest handler of
the board level on top of it, the deepest handler of the fast level on
top of that."""
import os
import re
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOOL = os.path.join(ROOT, "tools", "stack_usage.py")


def node(name, frame):
    return f'node: {{ title: "{name}" label: "{name}\\nx.c:1:1\\n{frame} bytes (static)" }}\n'


def edge(a, b):
    return f'edge: {{ sourcename: "{a}" targetname: "{b}" label: "x.c:2:2" }}\n'


GRAPH = ("graph: { title: \"x.c\"\n"
         + node("reset", 8) + node("main", 100) + node("leaf", 20)
         + node("isr_a", 10) + node("a1", 50) + node("isr_b", 5)
         + node("fast", 4) + node("f1", 30) + node("fast2", 2)
         + edge("reset", "main") + edge("main", "leaf")
         + edge("isr_a", "a1") + edge("fast", "f1") + "}\n")


def run(tmp_path, *args):
    ci = tmp_path / "x.ci"
    ci.write_text(GRAPH)
    res = subprocess.run([sys.executable, TOOL, "--root", "reset", *args, str(ci)],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    return int(re.search(r"= (\d+) bytes", res.stdout).group(1)), res.stdout


def test_board_level_on_main(tmp_path):
    total, out = run(tmp_path, "--isrs", "isr_a,isr_b")
    assert total == 128 + 60 + 36  # main's path, then isr_a -> a1 with its entry frame
    assert "fast" not in out


def test_fast_level_on_top(tmp_path):
    total, out = run(tmp_path, "--isrs", "isr_a,isr_b", "--fast-isrs", "fast,fast2,absent")
    assert total == 128 + (60 + 36) + (34 + 36)
    assert "the deepest fast interrupt, above it, fast: 70 bytes" in out


def test_fast_level_alone(tmp_path):
    total, _out = run(tmp_path, "--fast-isrs", "fast")
    assert total == 128 + 34 + 36
