"""tools/cluster: the capture shards and the reconstruction's parts as Dask tasks, on a cluster
whose worker is killed in the middle of a render, and on a local cluster (README.md, "Past one
machine"); the joined model is the one a plain local run makes."""
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from e2e_cli import LUMITREE, ROOT, lumitree

pytest.importorskip("distributed")
# Debian 12's tornado warns about an event-loop call that its own distributed makes.
pytestmark = pytest.mark.filterwarnings("ignore:make_current is deprecated:DeprecationWarning")

CLUSTER = os.path.join(ROOT, "tools", "cluster.py")
SCENE = os.path.join(ROOT, "example_scenes", "glossy_spheres.py")
# 10 views of 16 px in 4 shards: each shard is a Blender run of about two seconds.
CAPTURE = ["--", "--resolution", "16", "--samples", "4", "--rings", "2", "--per-ring", "4",
           "--test-views", "2"]


def children(pid):
    """The processes whose parent is `pid`, with their command names."""
    out = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                stat = f.read()
        except OSError:
            continue
        name = stat[stat.index("(") + 1:stat.rindex(")")]
        ppid = int(stat[stat.rindex(")") + 2:].split()[1])
        if ppid == pid:
            out[int(entry)] = name
    return out


def alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split(") ")[1][0] != "Z"
    except OSError:
        return False


@pytest.fixture
def scheduler(tmp_path):
    """A scheduler and two single-threaded workers without nannies, so that a killed worker
    stays dead and its task has to move to the other one."""
    file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen(["dask-scheduler", "--scheduler-file", str(file), "--port", "0",
                               "--no-dashboard"], stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL)]
    for _ in range(60):
        if file.exists() and file.read_text().strip():
            break
        time.sleep(0.25)
    workers = [subprocess.Popen(["dask-worker", "--scheduler-file", str(file), "--nthreads", "1",
                                 "--no-nanny", "--no-dashboard"], stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL) for _ in range(2)]
    procs += workers
    from distributed import Client
    address = json.loads(file.read_text())["address"]
    with Client(address, timeout="30s") as c:
        c.wait_for_workers(2, timeout=60)
    yield address, workers
    for p in procs:
        p.kill()
        p.wait()


def run_cluster(out, *extra, method="diffuse", env=None):
    return subprocess.Popen([sys.executable, CLUSTER, SCENE, "-o", str(out), "--shards", "4",
                             "--method", method, *extra, *CAPTURE],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def command_line(pid):
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as f:
            return f.read().split(b"\0")
    except OSError:
        return []


def slow_parts(tmp_path):
    """An environment whose LUMITREE_BIN waits 3 s before a part's reconstruct and then becomes
    the real lumitree (exec keeps the pid and the parent-death signal), so that a part's process
    is certain to be seen running: a 16 px part alone lasts a few milliseconds."""
    wrapper = tmp_path / "slow-lumitree"
    wrapper.write_text(f"#!{sys.executable}\nimport os, sys, time\n"
                       "if '--part' in sys.argv:\n    time.sleep(3)\n"
                       f"os.execv({LUMITREE!r}, [{LUMITREE!r}] + "
                       "sys.argv[1:])\n")
    wrapper.chmod(0o755)
    return dict(os.environ, LUMITREE_BIN=str(wrapper))


def kill_worker_running(proc, workers, wanted):
    """Kills the first worker seen with a child process for which `wanted(name, argv)` holds.
    Returns that worker and its child's pid."""
    deadline = time.monotonic() + 300
    while proc.poll() is None and time.monotonic() < deadline:
        for w in workers:
            for pid, name in children(w.pid).items():
                if wanted(name, command_line(pid)):
                    w.send_signal(signal.SIGKILL)
                    return w, pid
        time.sleep(0.05)
    return None, None


def wait_dead(pid):
    for _ in range(100):
        if not alive(pid):
            return True
        time.sleep(0.05)
    return False


def check_run(out, stdout):
    # diffuse is a per-point method: its reconstruction ran as the default 4 parts and a join.
    assert stdout.count("fitted in") == 4, stdout
    # The plan wrote each part's samples and names them, so no part decoded the views again
    # (test_parts_e2e.py checks that a part reads the file its plan names).
    assert sorted(p.name for p in (out / "parts").iterdir()) == [
        "p1.part", "p2.part", "p3.part", "p4.part", "plan.json",
        *(f"plan.json.{i}.samples" for i in (1, 2, 3, 4))]
    plan = json.loads((out / "parts" / "plan.json").read_text())
    assert [p["samples_file"] for p in plan["parts"]] == [
        f"plan.json.{i}.samples" for i in (1, 2, 3, 4)]
    doc = json.loads((out / "dataset" / "transforms.json").read_text())
    assert [f["index"] for f in doc["frames"]] == list(range(10))
    assert "shard" not in doc["lumitree"]
    assert not [p for p in out.rglob("*") if ".partial-" in p.name]
    # The model is the one a plain local reconstruct makes of the same dataset, byte for byte.
    lumitree("reconstruct", out / "dataset", "-o", out / "local.lumitree", "--method", "diffuse")
    assert (out / "model.lumitree").read_bytes() == (out / "local.lumitree").read_bytes()


def test_a_worker_killed_mid_render_has_its_shard_rerun(scheduler, tmp_path):
    address, workers = scheduler
    out = tmp_path / "out"
    proc = run_cluster(out, "--scheduler", address)
    killed, orphan = kill_worker_running(proc, workers, lambda name, argv: "blender" in name)
    stdout, stderr = proc.communicate(timeout=300)
    assert killed is not None, "no worker was seen rendering"
    assert proc.returncode == 0, stderr
    assert stdout.count("rendered in") == 4, stdout
    # The killed worker's Blender died with it instead of finishing into the shard.
    assert wait_dead(orphan)
    check_run(out, stdout)


def test_a_worker_killed_mid_part_has_its_part_rerun(scheduler, tmp_path):
    address, workers = scheduler
    out = tmp_path / "out"
    proc = run_cluster(out, "--scheduler", address, env=slow_parts(tmp_path))
    killed, orphan = kill_worker_running(proc, workers,
                                         lambda name, argv: b"--part" in argv)
    stdout, stderr = proc.communicate(timeout=300)
    assert killed is not None, "no worker was seen fitting a part"
    assert proc.returncode == 0, stderr
    # The killed part's process died with its worker; its part ran again on the other worker,
    # and the join read only complete parts (check_run: the four, and the local run's bytes).
    assert wait_dead(orphan)
    check_run(out, stdout)


def test_a_local_cluster_runs_the_same_steps(tmp_path):
    out = tmp_path / "out"
    proc = run_cluster(out, "--workers", "2")
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert "2 workers" in stdout and "merged 4 shards" in stdout, stdout
    check_run(out, stdout)
    # A second run refuses to replace the results unless asked.
    again = run_cluster(out, "--workers", "1")
    _, stderr = again.communicate(timeout=300)
    assert again.returncode == 2 and "use --overwrite" in stderr, stderr


def test_a_scene_fit_is_one_reconstruction_task(tmp_path):
    out = tmp_path / "out"
    proc = run_cluster(out, "--workers", "2", method="auto")
    stdout, stderr = proc.communicate(timeout=300)
    assert proc.returncode == 0, stderr
    assert "auto fits the whole scene at once: one task" in stdout, stdout
    assert "fitted in" not in stdout and not (out / "parts").exists()
    lumitree("reconstruct", out / "dataset", "-o", out / "local.lumitree", "--method", "auto")
    assert (out / "model.lumitree").read_bytes() == (out / "local.lumitree").read_bytes()
