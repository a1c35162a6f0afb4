"""The environment file format, the patrolling_sim import, sim --env."""
import json
import os

import numpy as np
import pytest

from tripatrol.env import FORMAT, build, env_from_json_obj, env_to_json_obj, load_env_file, resolve, save_env
from tripatrol.env.rosgraph import parse_ros_graph
from tripatrol.errors import TripatrolError
from tripatrol.graph import load_graph
from tripatrol.sim import run_graph

DATA = os.path.join(os.path.dirname(__file__), "data")


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("TRIPATROL_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


@pytest.mark.parametrize("name", ["paper193", "hardware16", "chain4:3", "random:4:300"])
def test_round_trip(tmp_path, name):
    env = build(name)
    path = tmp_path / "env.json"
    save_env(env, path)
    obj = json.loads(path.read_text())
    assert obj["format"] == FORMAT
    assert obj["adjacency"] == env.graph.adjacency
    back = load_env_file(path)
    assert back.name == env.name
    assert np.array_equal(back.points, env.points)  # floats survive exactly
    assert np.array_equal(back.triangles, env.triangles)
    assert np.array_equal(back.owners, env.owners)
    assert back.start == env.start
    assert np.array_equal(back.graph.offsets, env.graph.offsets)
    assert np.array_equal(back.graph.arcs, env.graph.arcs)
    assert back.region.area == pytest.approx(env.region.area)
    assert env_to_json_obj(back) == obj
    # the plain graph loader reads it too, to the same graph
    g = load_graph(path)
    assert np.array_equal(g.arcs, env.graph.arcs)


def test_chain4_file_records_start(tmp_path):
    env = build("chain4:4")
    path = tmp_path / "c.json"
    save_env(env, path)
    obj = json.loads(path.read_text())
    assert obj["start"] == env.start and len(obj["start"]) == 1


def test_adjacency_only_file_works(tmp_path):
    path = tmp_path / "g.json"
    path.write_text(json.dumps({"adjacency": [[1], [0, 2], [1]]}))
    env = resolve(str(path))
    assert env.n == 3 and env.points is None
    r = run_graph(env.graph, "lrv-v", starts=[0], steps=12)
    assert r.max_refresh == 4
    assert env.dual_diameter() == 2


BAD = [
    ([], "expected a JSON object"),
    ({"format": "other/2", "adjacency": [[]]}, "unsupported format"),
    ({"points": [[0, 0]]}, "missing the \"adjacency\""),
    ({"adjacency": [[1], []]}, "asymmetric"),
    ({"adjacency": [[1], [0]], "triangles": [[0, 1, 2], [0, 2, 3]]}, "without \"points\""),
    ({"adjacency": [[1], [0]], "points": [[0, 0], [1, 0]], "triangles": [[0, 1, 2], [0, 2, 3]]}, "outside"),
    ({"adjacency": [[1], [0]], "points": [[0, 0], "x"], "triangles": []}, "not a pair"),
    ({"adjacency": [[1], [0]], "points": [[0, 0], [1, 0], [1, 1], [0, 1]],
      "triangles": [[0, 1, 2], [0, 2, 3]], "owners": [0]}, "1 owners for 2"),
    ({"adjacency": [[], []], "points": [[0, 0], [1, 0], [1, 1], [0, 1]],
      "triangles": [[0, 1, 2], [0, 2, 3]]}, "not the dual graph"),
    ({"adjacency": [[1], [0]], "points": [[0, 0], [1, 0], [1, 1], [0, 1]],
      "triangles": [[0, 2, 1], [0, 2, 3]]}, "clockwise"),
    ({"adjacency": [[1], [0]], "points": [[0, 0], [1, 0], [1, 1], [0, 1]],
      "triangles": [[0, 1, 1], [0, 2, 3]]}, "repeats a robot"),
    ({"adjacency": [[1], [0]], "start": [5]}, "out of range"),
    ({"adjacency": [[1], [0]], "region": {"outer": [[0, 0], [2, 2], [2, 0], [0, 2]]}}, "intersects itself"),
    ({"adjacency": [[1], [0]], "worstcase": 3}, "must be an object"),
]


@pytest.mark.parametrize("obj,message", BAD)
def test_malformed(obj, message):
    with pytest.raises(TripatrolError, match=message):
        env_from_json_obj(obj, "f.json")


def test_valid_small_file_with_owners():
    obj = {"adjacency": [[1], [0]], "points": [[0, 0], [1, 0], [1, 1], [0, 1]],
           "triangles": [[0, 1, 2], [0, 2, 3]], "owners": [1, 3]}
    env = env_from_json_obj(obj)
    from tripatrol.env import check_ownership
    v = check_ownership(env)
    assert len(v) == 1 and "owners 1 and 3" in v[0]
    obj["owners"] = [0, 2]
    assert check_ownership(env_from_json_obj(obj)) == []


def test_not_json(tmp_path):
    p = tmp_path / "x.json"
    p.write_text("{not json")
    with pytest.raises(TripatrolError, match="not valid JSON"):
        load_env_file(p)
    with pytest.raises(TripatrolError, match="no such file"):
        resolve(str(tmp_path / "missing.json"))


def test_ros_graph_import():
    env = load_env_file(os.path.join(DATA, "tiny.graph"))
    assert env.name == "tiny"
    assert env.graph.adjacency == [[1, 3], [0, 2], [1, 3], [0, 2]]
    assert env.extra["arc_costs"] == [[20, 30], [20, 25], [25, 20], [30, 20]]
    assert env.extra["arc_directions"][0] == ["E", "N"]
    ros = env.extra["ros"]
    assert ros == {"dimension": 4, "width": 100, "height": 80, "resolution": 0.1, "offset": [1.5, -2.0]}
    assert env.extra["vertex_positions"][0] == pytest.approx([10 * 0.1 + 1.5, 10 * 0.1 - 2.0])
    # patrol it: a 4-cycle
    assert run_graph(env.graph, "lrv-v", starts=[0], steps=20).max_refresh == 4


def test_ros_graph_old_header_and_round_trip(tmp_path):
    env = load_env_file(os.path.join(DATA, "tiny_old.graph"))
    assert env.graph.adjacency == [[1], [0, 2], [1]]
    assert env.extra["ros"]["offset"] == [0.0, 0.0]
    assert env.extra["arc_costs"] == [[7], [7, 9], [9]]
    path = tmp_path / "ros.json"
    save_env(env, path)
    back = load_env_file(path)
    assert back.extra["arc_costs"] == env.extra["arc_costs"]
    assert back.extra["vertex_positions"] == env.extra["vertex_positions"]


@pytest.mark.parametrize("text,message", [
    ("", "empty"),
    ("2 10 10 0.1 0 0  0 1 1 1 1 E 5", "ends early"),
    ("2 10 10 0.1 0 0  0 1 1 1 1 E 5  1 2 2 0", "does not list"),
    ("2 10 10 0.1 0 0  0 1 1 1 1 E 5  7 2 2 1 0 W 5", "numbered 7"),
    ("2 10 10 zero 0 0", "not a number"),
    ("2 10 10 0.1 0 0  0 1 1 1 1 E 5  1 2 2 1 0 W 5 99", "unexpected"),
])
def test_ros_graph_errors(text, message):
    with pytest.raises(TripatrolError, match=message):
        parse_ros_graph(text, "bad.graph")
