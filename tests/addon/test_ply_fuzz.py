"""A fuzz-style property test of the add-on's PLY reader (libFuzzer does not reach Python): many
seeded mutations of a valid lumitree export (bit flips, truncation, spliced and repeated bytes,
edited header lines) each either read as a well-formed point table or raise PlyError, the one
error the import operator reports. Anything else (an IndexError, a MemoryError, a numpy error, a
hang) is a defect."""
import os
import random
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "blender"))
import plyfile  # noqa: E402
from lumitree.core.ply import PlyError, read_lumitree_ply  # noqa: E402

CASES = 5000  # about 1.5 s here; the seed makes every run the same


@pytest.fixture(scope="module")
def valid(tmp_path_factory):
    n = 5
    pos = np.arange(3 * n, dtype=np.float32).reshape(n, 3)
    floats = {"lobe_count": np.ones(n, np.float32)}
    for f in plyfile.LOBE_FIELDS:
        floats["lobe0_" + f] = np.linspace(1, 2, n).astype(np.float32)
    path = tmp_path_factory.mktemp("ply") / "m.ply"
    plyfile.write(str(path), pos, np.full((n, 3), 0.25, np.float32), floats)
    return path.read_bytes()


def _header_edit(data, rng):
    end = data.find(b"end_header\n")
    lines = data[:end].split(b"\n")
    i = rng.randrange(len(lines))
    choice = rng.randrange(5)
    if choice == 0:
        lines[i] = b"element vertex " + str(rng.choice([0, -1, 2**63, 2**31, 10**12])).encode()
    elif choice == 1:
        lines[i] = b"property " + rng.choice([b"list uchar int", b"double", b"char", b""]) + b" x"
    elif choice == 2:
        del lines[i]
    elif choice == 3:
        lines.insert(i, lines[rng.randrange(len(lines))])
    else:
        lines[i] = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40)))
    return b"\n".join(lines) + data[end:]


def _mutate(data, rng):
    data = bytearray(data)
    for _ in range(rng.randrange(1, 4)):
        op = rng.randrange(6)
        if op == 0 and data:
            for _ in range(rng.randrange(1, 8)):
                data[rng.randrange(len(data))] ^= 1 << rng.randrange(8)
        elif op == 1:
            data = data[:rng.randrange(len(data) + 1)]
        elif op == 2 and data:
            a = rng.randrange(len(data))
            data[a:a] = data[a:a + rng.randrange(1, 64)] * rng.randrange(1, 4)
        elif op == 3 and b"end_header\n" in data:
            data = bytearray(_header_edit(bytes(data), rng))
        elif op == 4 and data:
            a = rng.randrange(len(data))
            data[a:a + 4] = rng.choice([b"\xff\xff\x7f\x7f", b"\x00\x00\xc0\x7f",
                                        b"\x00\x00\x80\x7f"])
        else:
            data += bytes(rng.randrange(256) for _ in range(rng.randrange(1, 32)))
    return bytes(data)


def test_mutated_exports_read_or_raise_ply_error(valid, tmp_path):
    rng = random.Random(20261215)
    path = tmp_path / "fuzzed.ply"
    outcomes = {"read": 0, "PlyError": 0}
    for case in range(CASES):
        data = _mutate(valid, rng)
        path.write_bytes(data)
        try:
            ply = read_lumitree_ply(str(path))
        except PlyError as e:
            assert str(path) in str(e), e  # every message names the file
            outcomes["PlyError"] += 1
            continue
        except Exception as e:  # noqa: BLE001 - the property under test
            pytest.fail(f"case {case}: {type(e).__name__}: {e}\ninput: {data!r}")
        outcomes["read"] += 1
        assert ply.count >= 0
        for name, column in ply.columns.items():
            assert len(column) == ply.count, name
            assert np.all(np.isfinite(column)), name
    # Both outcomes occur, so the mutations neither all break the file nor all miss it.
    assert outcomes["read"] > 0 and outcomes["PlyError"] > 0, outcomes
