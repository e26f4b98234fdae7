"""The reconstruction methods, as the lumitree executable's registry lists them (bpy-free).

`lumitree methods --json` is the one list of methods (native/README.md, "Methods"); the
Reconstruct panel, the sweep and the tests read it here instead of keeping their own copies.
"""

from __future__ import annotations

import json
import os
import subprocess
from dataclasses import dataclass
from typing import Dict, List, Tuple

CAPABILITIES = ("scene_fit", "phong_lobes", "normal_axis", "reference")


class MethodsError(Exception):
    """One line for the user's report."""


@dataclass(frozen=True)
class Method:
    name: str
    id: int  # stored in model files
    summary: str
    capabilities: Dict[str, bool]


@dataclass(frozen=True)
class MethodList:
    default: str
    methods: Tuple[Method, ...]

    def names(self) -> List[str]:
        return [m.name for m in self.methods]

    def with_capability(self, capability: str) -> List[str]:
        return [m.name for m in self.methods if m.capabilities[capability]]


def parse(text: str, source: str = "lumitree methods --json") -> MethodList:
    """The method list from the executable's JSON; MethodsError naming the field otherwise."""
    try:
        doc = json.loads(text)
    except ValueError as e:
        raise MethodsError(f"{source}: not JSON ({e})") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("methods"), list):
        raise MethodsError(f"{source}: methods: expected a list")
    methods = []
    for i, entry in enumerate(doc["methods"]):
        where = f"{source}: methods[{i}]"
        if not isinstance(entry, dict):
            raise MethodsError(f"{where}: expected an object")
        name, ident, summary = entry.get("name"), entry.get("id"), entry.get("summary")
        caps = entry.get("capabilities")
        if not isinstance(name, str) or not name:
            raise MethodsError(f"{where}.name: expected a word")
        if not isinstance(ident, int) or isinstance(ident, bool) or ident < 0:
            raise MethodsError(f"{where}.id: expected a non-negative integer")
        if not isinstance(summary, str):
            raise MethodsError(f"{where}.summary: expected a string")
        if not isinstance(caps, dict) or any(not isinstance(caps.get(c), bool)
                                             for c in CAPABILITIES):
            raise MethodsError(f"{where}.capabilities: expected {', '.join(CAPABILITIES)} "
                               "as true or false")
        methods.append(Method(name, ident, summary, {c: caps[c] for c in CAPABILITIES}))
    names = [m.name for m in methods]
    if not methods or len(set(names)) != len(names):
        raise MethodsError(f"{source}: methods: expected at least one, each named once")
    if doc.get("default") not in names:
        raise MethodsError(f"{source}: default: expected one of {', '.join(names)}")
    return MethodList(doc["default"], tuple(methods))


_cache: Dict[Tuple[str, float], MethodList] = {}


def query(executable: str, timeout_s: float = 10.0) -> MethodList:
    """Runs `EXECUTABLE methods --json`, once per build of the executable (cached by its path and
    modification time); MethodsError with one line if it cannot."""
    try:
        key = (os.path.abspath(executable), os.path.getmtime(executable))
    except OSError:
        raise MethodsError(f"lumitree executable not found: '{executable}'") from None
    if key not in _cache:
        try:
            proc = subprocess.run([executable, "methods", "--json"], capture_output=True,
                                  text=True, timeout=timeout_s)
        except (OSError, subprocess.TimeoutExpired) as e:
            raise MethodsError(f"{executable} methods --json: {e}") from None
        if proc.returncode != 0:
            last = (proc.stderr.strip().splitlines() or ["no message"])[-1]
            raise MethodsError(f"{executable} methods --json: exit {proc.returncode}: {last}")
        _cache[key] = parse(proc.stdout, f"{executable} methods --json")
    return _cache[key]
