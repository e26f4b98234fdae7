"""Hostile and careless input ends in one error line and a non-zero exit, never an abort; inputs
stay byte for byte as they were; signals and crashes leave no temporary files behind."""
import json
import os
import shutil
import signal
import socket
import struct
import subprocess
import time

import pytest

from e2e_cli import LUMITREE, diffuse_case, digest, lumitree


def _fnv1a64(data):
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def _one_error_line(proc):
    assert proc.returncode not in (0, -6, 134), (proc.returncode, proc.stderr)
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("lumitree: error: "), lines[0]
    assert "terminate called" not in proc.stderr and "internal" not in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def case(datasets, tmp_path_factory):
    return diffuse_case(datasets["diffuse_only"], tmp_path_factory.mktemp("hardening"))


def _set(path, value):
    def mutate(doc):
        obj = doc
        for key in path[:-1]:
            obj = obj[key]
        obj[path[-1]] = value
    return mutate


# (mutation of transforms.json, text expected in the one error line)
DATASET_CASES = {
    "number_beyond_double": (lambda doc: "RAW:" + json.dumps(doc).replace(
        '"fl_x": ', '"fl_x": 1e400, "x": ', 1), "not valid JSON"),
    "split_not_a_string": (_set(["frames", 0, "split"], 3), "frames[0].split"),
    "kind_not_a_string": (_set(["frames", 1, "kind"], {"a": 1}), "frames[1].kind"),
    "huge_view": (lambda doc: doc.update(w=60000, h=60000), "per view"),
    "version_wraps": (_set(["lumitree", "format_version"], 4294967297), "format_version"),
    "width_wraps": (_set(["w"], 4294967344), "w: expected an integer"),
    "frame_width_negative": (_set(["frames", 2, "w"], -64), "frames[2].w"),
    "frame_focal_negative": (_set(["frames", 2, "fl_x"], -50.0), "frames[2].fl_x"),
    "frame_focal_zero": (_set(["frames", 2, "fl_y"], 0), "frames[2].fl_y"),
    "alpha_threshold_zero": (_set(["lumitree", "alpha_threshold"], 0), "alpha_threshold"),
    "bottom_row": (lambda doc: doc["frames"][3]["transform_matrix"][3].__setitem__(0, 0.25),
                   "frames[3].transform_matrix[3]"),
    "matrix_string": (lambda doc: doc["frames"][3]["transform_matrix"][1].__setitem__(1, "1"),
                      "frames[3].transform_matrix[1][1]"),
    "frames_not_a_list": (_set(["frames"], {"0": 1}), "frames: expected a list"),
    # The operating system would cut the name at the NUL and read or write another file.
    "file_path_with_nul": (_set(["frames", 0, "file_path"], "train/000.exr\u0000x"),
                           "frames[0].file_path"),
    "transforms_is_a_folder": (None, "is a directory"),
}


@pytest.mark.parametrize("name", sorted(DATASET_CASES))
@pytest.mark.parametrize("command", ["reconstruct", "render", "compare", "normals"])
def test_bad_dataset_fields_fail_with_one_line(case, tmp_path, name, command):
    good, model = case
    ds = tmp_path / "ds"
    shutil.copytree(good, ds)
    mutate, needle = DATASET_CASES[name]
    transforms = ds / "transforms.json"
    if mutate is None:
        transforms.unlink()
        transforms.mkdir()
    else:
        doc = json.loads(transforms.read_text())
        text = mutate(doc)
        transforms.write_text(text[4:] if isinstance(text, str) else json.dumps(doc))
    before = digest(ds)
    out = tmp_path / "out"
    out.mkdir()
    args = {"reconstruct": ("reconstruct", ds, "-o", out / "m.lt"),
            "render": ("render", model, "--dataset", ds, "-o", out / "r"),
            "compare": ("compare", out, "--dataset", ds),
            "normals": ("normals", ds, "--json", out / "n.json")}[command]
    line = _one_error_line(lumitree(*args, check=False))
    assert needle in line, line
    assert "transforms.json" in line, line
    assert digest(ds) == before
    assert os.listdir(out) == []


def _model_with(model, tmp_path, offset, fmt, value):
    """A copy of `model` with one payload field replaced and the checksum made right again,
    as a crafted file would have it (the checksum guards against corruption, not attack)."""
    data = bytearray(model.read_bytes())
    struct.pack_into(fmt, data, offset, value)
    struct.pack_into("<Q", data, 24, _fnv1a64(bytes(data[32:])))
    out = tmp_path / "crafted.lt"
    out.write_bytes(bytes(data))
    return out


# Payload offsets (appearance/model_file.h): 32-byte header, then estimator u32, edge u32,
# voxel_m f64, samples u64, raw bytes u64, leaves u64.
MODEL_CASES = {
    "leaf_count_overflows": (64, "<Q", 0xFFFFFFFFFFFFFFFF, "truncated leaves"),
    "leaf_count_times_bytes_wraps": (64, "<Q", (1 << 64) // 24 + 1, "truncated leaves"),
    "voxel_nan": (40, "<d", float("nan"), "voxel_m"),
    "voxel_negative": (40, "<d", -0.01, "voxel_m"),
    "voxel_huge": (40, "<d", 1e30, "voxel_m"),
    "edge_not_power_of_two": (36, "<I", 3, "quadtree_edge"),
    "estimator_unknown": (32, "<I", 9, "background_estimator"),
}


@pytest.mark.parametrize("name", sorted(MODEL_CASES))
@pytest.mark.parametrize("command", ["info", "export", "render"])
def test_crafted_models_fail_with_one_line(case, tmp_path, name, command):
    ds, model = case
    offset, fmt, value, needle = MODEL_CASES[name]
    crafted = _model_with(model, tmp_path, offset, fmt, value)
    out = tmp_path / "out"
    out.mkdir()
    args = {"info": ("info", crafted),
            "export": ("export", crafted, "-o", out / "m.ply"),
            "render": ("render", crafted, "--dataset", ds, "-o", out / "r")}[command]
    line = _one_error_line(lumitree(*args, check=False))
    assert "crafted.lt" in line and needle in line, line
    assert os.listdir(out) == []


@pytest.mark.parametrize("args, needle", [
    (("--threads", "100000"), "--threads"),
    (("--refine-lights-min-exponent", "nan"), "--refine-lights-min-exponent"),
    (("--voxel", "nan"), "--voxel"),
    (("--voxel", "-0.1"), "--voxel"),
    (("--voxel-scale", "inf"), "--voxel-scale"),
    (("--quadtree-edge", "100000"), "--quadtree-edge"),
    (("--surfel-margin", "nan"), "--surfel-margin"),
    (("--method", "mystery"), "--method"),
])
def test_bad_options_fail_with_one_usage_line(case, tmp_path, args, needle):
    ds, _ = case
    proc = lumitree("reconstruct", ds, "-o", tmp_path / "m.lt", *args, check=False)
    line = _one_error_line(proc)
    assert needle in line, line
    assert not (tmp_path / "m.lt").exists()


def test_render_scale_nan_is_refused(case, tmp_path):
    ds, model = case
    proc = lumitree("render", model, "--dataset", ds, "-o", tmp_path / "r", "--splat-scale", "nan",
                    check=False)
    assert "--splat-scale" in _one_error_line(proc)
    assert proc.returncode == 2
    assert not (tmp_path / "r").exists()


def _temporaries(folder):
    return [p.name for p in folder.rglob("*") if ".tmp-" in p.name]


def _host_tag():
    return "%08x" % (_fnv1a64(socket.gethostname().encode()) & 0xFFFFFFFF)


def test_stale_temporaries_of_ended_processes_are_removed(case, tmp_path):
    ds, _ = case
    ended = subprocess.Popen(["true"])
    ended.wait()
    stale = tmp_path / f".m.tmp-{_host_tag()}-{ended.pid}-0.lt"
    live = tmp_path / f".m.tmp-{_host_tag()}-{os.getpid()}-0.lt"
    foreign = tmp_path / f".m.tmp-{'0' * 8 if _host_tag() != '0' * 8 else '1' * 8}-{ended.pid}-0.lt"
    for p in (stale, live, foreign):
        p.write_bytes(b"half a model")
    lumitree("reconstruct", ds, "-o", tmp_path / "m.lt", "--method", "diffuse")
    assert not stale.exists()
    assert live.exists() and foreign.exists()  # a live process's, another machine's


def test_output_names_up_to_name_max_are_written(case, tmp_path):
    _, model = case
    name = "p" * (255 - len(".ply")) + ".ply"
    lumitree("export", model, "-o", tmp_path / name)
    assert (tmp_path / name).stat().st_size > 0
    assert _temporaries(tmp_path) == []


def test_an_unwritable_timings_file_fails_first_and_keeps_the_old_model(case, tmp_path):
    ds, _ = case
    model = tmp_path / "m.lt"
    model.write_bytes(b"an older model")
    for timings in (tmp_path / "absent" / "t.json", tmp_path):
        proc = lumitree("reconstruct", ds, "-o", model, "--timings", timings, check=False)
        assert "--timings" in _one_error_line(proc)
        assert model.read_bytes() == b"an older model"
    assert sorted(os.listdir(tmp_path)) == ["m.lt"]


# A shim for LD_PRELOAD that makes rename(2) fail onto any path containing
# $LUMITREE_TEST_FAIL_RENAME_TO, as a full or foreign file system would at a commit.
_RENAME_SHIM = r"""
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <stdlib.h>
#include <string.h>
int rename(const char* from, const char* to) {
  const char* fail = getenv("LUMITREE_TEST_FAIL_RENAME_TO");
  if (fail && strstr(to, fail)) { errno = EXDEV; return -1; }
  int (*real)(const char*, const char*) =
      (int (*)(const char*, const char*))dlsym(RTLD_NEXT, "rename");
  return real(from, to);
}
"""


def test_a_timings_file_that_fails_at_its_rename_keeps_the_old_model(case, tmp_path):
    """The last failure path of reconstruct: both outputs written, the timings' rename fails.
    The model is renamed only after it, so the older model stays and no temporary remains."""
    ds, _ = case
    shim_c, shim = tmp_path / "shim.c", tmp_path / "shim.so"
    shim_c.write_text(_RENAME_SHIM)
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(shim), str(shim_c), "-ldl"], check=True)
    out = tmp_path / "out"
    out.mkdir()
    model, timings = out / "m.lt", out / "t.json"
    model.write_bytes(b"an older model")
    env = dict(os.environ, LD_PRELOAD=str(shim), LUMITREE_TEST_FAIL_RENAME_TO="t.json",
               ASAN_OPTIONS="verify_asan_link_order=0")  # the sanitizer tier's build too
    proc = subprocess.run([LUMITREE, "-q", "reconstruct", str(ds), "-o", str(model),
                           "--method", "diffuse", "--timings", str(timings)],
                          capture_output=True, text=True, env=env, timeout=600)
    line = _one_error_line(proc)
    assert "t.json: cannot write" in line, line
    assert model.read_bytes() == b"an older model"
    assert sorted(os.listdir(out)) == ["m.lt"]


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_signals_leave_no_temporary_files(datasets, tmp_path, sig, code):
    """The signal lands at several points of a run (some before any output exists, some while
    views are written); each run either finishes or ends on the signal, and leaves no temporary
    file. That a signal during a write removes the file is tests/native/util's."""
    ds = datasets["glossy_spheres"]
    model = tmp_path / "m.lt"
    lumitree("reconstruct", ds, "-o", model, "--method", "phong")
    outcomes = set()
    for delay in (0.05, 0.2, 0.4, 0.8):
        out = tmp_path / f"r{delay}"
        proc = subprocess.Popen([LUMITREE, "-q", "render", str(model), "--dataset", str(ds),
                                 "-o", str(out), "--split", "all"],
                                stderr=subprocess.PIPE, text=True)
        time.sleep(delay)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=120)
        # -sig: the signal came before main installed its handler, when no output exists yet.
        assert proc.returncode in (0, code, -sig), (proc.returncode, err)
        outcomes.add(proc.returncode)
        assert _temporaries(tmp_path) == [], delay
    assert code in outcomes  # at least one run was interrupted, so the case was exercised
