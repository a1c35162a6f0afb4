"""Environments: regions, their triangulations, dual graphs and owners.

- ``Region`` (region.py): a polygonal outline with holes, checked;
- ``triangulate`` (triangulate.py): Shewchuk's Triangle, well-shaped
  triangles with a maximum side length;
- ``Env`` (model.py): robots, triangles, dual graph, owners, start hints;
- ``assign_owners`` / ``check_ownership`` (ownership.py);
- named environments (named.py), worst-case families (families.py);
- the file format (fileformat.py) and the patrolling_sim import (rosgraph.py);
- pictures (draw.py, imported on demand).

What a policy does on these environments (cover and refresh times, growth
laws, the worst-case search) runs patrols, so it lives above tripatrol.sim,
in tripatrol.worstcase.

``resolve(text)`` turns a command-line NAME|FILE into an Env.
"""
from __future__ import annotations

import os

from ..errors import TripatrolError
from .fileformat import FORMAT, env_from_json_obj, env_to_json_obj, load_env_file, save_env
from .model import Env, env_from_mesh
from .named import build, is_name, list_names
from .ownership import assign_owners, check_ownership
from .region import Region
from .triangulate import triangulate


def build_region_env(region: Region, max_side: float, min_angle: float = 20.0,
                     name: str = "region") -> Env:
    """Triangulate a region and make it an environment."""
    pts, tris = triangulate(region, max_side, min_angle=min_angle)
    return env_from_mesh(pts, tris, name=name, region=region, max_side=max_side,
                         min_angle=min_angle, renumber=False)


def resolve(text: str) -> Env:
    """An environment from a NAME (see ``list_names``) or a FILE (.json env
    or graph, .graph patrolling_sim map).  An existing file wins over a name."""
    text = str(text)
    if os.path.exists(text):
        return load_env_file(text)
    if text.endswith((".json", ".graph")) or os.sep in text:
        raise TripatrolError(f"{text}: no such file")
    return build(text)


__all__ = ["Env", "FORMAT", "Region", "assign_owners", "build", "build_region_env",
           "check_ownership", "env_from_json_obj", "env_from_mesh", "env_to_json_obj",
           "is_name", "list_names", "load_env_file", "resolve", "save_env", "triangulate"]
