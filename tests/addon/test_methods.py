"""The method list the add-on reads from `lumitree methods --json` (core/methods.py)."""
import json
import os

import pytest

from lumitree.core import methods

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
EXE = os.path.join(ROOT, "build", "bin", "lumitree")

CAPS = {"scene_fit": False, "phong_lobes": True, "normal_axis": True, "reference": False}
GOOD = {"default": "b", "methods": [{"name": "a", "id": 0, "summary": "A", "capabilities": CAPS},
                                    {"name": "b", "id": 9, "summary": "B", "capabilities": CAPS}]}


def test_a_listing_is_parsed_in_its_order():
    listing = methods.parse(json.dumps(GOOD))
    assert listing.default == "b" and listing.names() == ["a", "b"]
    assert listing.methods[1].id == 9 and listing.with_capability("phong_lobes") == ["a", "b"]
    assert listing.with_capability("scene_fit") == []


def _broken(**change):
    doc = json.loads(json.dumps(GOOD))
    for path, value in change.items():
        *where, key = path.split("__")
        node = doc
        for w in where:
            node = node[int(w)] if w.isdigit() else node[w]
        node[key] = value
    return json.dumps(doc)


@pytest.mark.parametrize("text,field", [
    ("{", "not JSON"),
    ("[]", "methods: expected a list"),
    (_broken(methods__0__name=""), "methods[0].name"),
    (_broken(methods__1__id=-1), "methods[1].id"),
    (_broken(methods__1__id=True), "methods[1].id"),
    (_broken(methods__0__summary=3), "methods[0].summary"),
    (_broken(methods__0__capabilities={"scene_fit": 1}), "methods[0].capabilities"),
    (_broken(methods__1__name="a"), "each named once"),
    (_broken(default="c"), "default: expected one of a, b"),
])
def test_a_malformed_listing_is_one_error_naming_the_field(text, field):
    with pytest.raises(methods.MethodsError) as e:
        methods.parse(text, "x.json")
    assert str(e.value).startswith("x.json: ") and field in str(e.value)
    assert "\n" not in str(e.value)


def test_the_build_lists_every_method_with_global_and_its_default():
    listing = methods.query(EXE)
    assert listing.default in listing.names()
    assert "global" in listing.names() and "raw" in listing.with_capability("reference")
    assert methods.query(EXE) is listing  # asked once per build


def test_a_missing_or_failing_executable_is_one_line(tmp_path):
    with pytest.raises(methods.MethodsError, match="not found"):
        methods.query(str(tmp_path / "no-such-lumitree"))
    script = tmp_path / "old-lumitree"
    script.write_text("#!/bin/sh\necho 'lumitree: error: unknown subcommand methods' >&2\nexit 2\n")
    script.chmod(0o755)
    with pytest.raises(methods.MethodsError, match="exit 2: lumitree: error: unknown subcommand"):
        methods.query(str(script))
