"""A capture and its reconstruction as Dask tasks (README.md, "Past one machine").

    tools/cluster SCENE -o OUT [--scheduler ADDRESS] [--shards N] [--parts P] [--workers W]
                  [--method M] [--overwrite] [-- render-dataset options]

Each shard of the capture (`render-dataset --shard I/N`) is one task; `lumitree dataset merge`
joins them. A per-point method's reconstruction is P more tasks, one per part (`lumitree dataset
partition`, then `reconstruct --partition PLAN --part I`), and `lumitree join` puts the model
together; a scene fit (auto, global) spans every part and is one task. With no scheduler
address, a local cluster of W single-threaded worker processes runs them; with one, any Dask
cluster does. Every worker must see this checkout, its build and OUT at the same paths (shared
storage). LUMITREE_BIN and LUMITREE_BLENDER name other lumitree and Blender executables.

A task's Blender or lumitree process is killed with the worker that runs it (PR_SET_PDEATHSIG),
and Dask reruns a dead worker's task elsewhere. Every output is written under a hidden name and
renamed into place once complete, so a killed attempt leaves nothing that a later step reads.

Layout: OUT/shards/sI (the shards), OUT/dataset (merged), OUT/parts/plan.json, its parts'
samples OUT/parts/plan.json.I.samples and OUT/parts/pI.part (a per-point method's parts),
OUT/model.lumitree.
"""
import argparse
import ctypes
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
# The lumitree executable every task runs: this checkout's build unless LUMITREE_BIN names another
# (read where tools/cluster starts; the workers must see the same path).
LUMITREE = os.environ.get("LUMITREE_BIN", os.path.join(ROOT, "build", "bin", "lumitree"))
HEADLESS = os.path.join(ROOT, "blender_addon", "lumitree", "headless.py")
PR_SET_PDEATHSIG = 1


class TaskError(RuntimeError):
    """A task's command failed; the message is its last error line."""


def _die_with_parent():
    """In the child, before exec: the kernel kills it when the thread that started it dies, so a
    killed worker takes its renders with it instead of leaving them to finish unobserved."""
    ctypes.CDLL("libc.so.6", use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


def _run(argv):
    proc = subprocess.run(argv, capture_output=True, text=True, preexec_fn=_die_with_parent)
    if proc.returncode != 0:
        lines = [ln for ln in (proc.stderr + proc.stdout).splitlines() if "error" in ln.lower()]
        raise TaskError(lines[-1] if lines else f"{argv[0]} exited with {proc.returncode}")
    return proc


def capture_shard(scene, out, index, count, options):
    """One shard, rendered by Blender itself (not through tools/render-dataset's shell pipe, so
    that Blender is the process the worker's death kills)."""
    blender = os.environ.get("LUMITREE_BLENDER", "blender")
    blend = [scene] if scene.endswith(".blend") else []
    t0 = time.perf_counter()
    _run([blender, "-b", *blend, "--factory-startup", "--python-exit-code", "1",
          "--python", HEADLESS, "--", scene, "-o", out, "--shard", f"{index}/{count}",
          "--overwrite", *options])
    return index, time.perf_counter() - t0, socket.gethostname()


def merge_shards(shards, out):
    _run([LUMITREE, "-q", "dataset", "merge", *shards, "-o", out, "--overwrite"])
    return out


def reconstruct(dataset, model, method):
    t0 = time.perf_counter()
    _run([LUMITREE, "-q", "reconstruct", dataset, "-o", model, "--method", method])
    return time.perf_counter() - t0


def partition(dataset, plan, parts):
    # The plan decodes the views once and writes each part's samples, so that no part decodes
    # every view again (native/README.md, "Parts").
    _run([LUMITREE, "-q", "dataset", "partition", dataset, "--parts", str(parts), "-o", plan,
          "--part-samples"])
    with open(plan) as f:
        return len(json.load(f)["parts"])


def reconstruct_part(dataset, plan, index, part, method):
    t0 = time.perf_counter()
    _run([LUMITREE, "-q", "reconstruct", dataset, "-o", part, "--method", method,
          "--partition", plan, "--part", str(index)])
    return index, time.perf_counter() - t0, socket.gethostname()


def join(plan, parts, model):
    _run([LUMITREE, "-q", "join", plan, *parts, "-o", model])
    return model


def _scene_fit_methods():
    doc = json.loads(_run([LUMITREE, "methods", "--json"]).stdout)
    return {m["name"] for m in doc["methods"] if m["capabilities"]["scene_fit"]}


def _parse(argv):
    p = argparse.ArgumentParser(
        prog="cluster", description="Capture a scene as Dask tasks, one per shard, then merge "
        "and reconstruct. Options after -- go to render-dataset (for example --resolution 128).")
    p.add_argument("scene", help="a .blend file or a Python scene script")
    p.add_argument("-o", "--output", required=True,
                   help="folder for shards/, dataset/ and model.lumitree")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="a running Dask scheduler, for example tcp://10.0.0.5:8786 (default: "
                        "start a local cluster)")
    p.add_argument("--shards", type=int, default=8, help="capture tasks (default 8)")
    p.add_argument("--parts", type=int, default=4,
                   help="reconstruction tasks for a per-point method (default 4)")
    p.add_argument("--workers", type=int, default=2,
                   help="local cluster: worker processes, one thread each (default 2)")
    p.add_argument("--method", default="auto", help="reconstruction method (default auto)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace an existing dataset and model in OUT")
    if "--" in argv:
        cut = argv.index("--")
        args = p.parse_args(argv[:cut])
        args.capture_options = argv[cut + 1:]
    else:
        args = p.parse_args(argv)
        args.capture_options = []
    return args


def _fail(message):
    sys.stderr.write(f"cluster: error: {message}\n")
    sys.exit(2)


def _check(args):
    if not os.path.isfile(args.scene):
        _fail(f"{args.scene}: scene file not found")
    if not os.access(LUMITREE, os.X_OK):
        _fail(f"{LUMITREE}: not built (run tools/setup)")
    if args.shards < 1 or args.workers < 1 or args.parts < 1:
        _fail("--shards, --parts and --workers must be at least 1")
    for name in ("dataset", "model.lumitree"):
        if os.path.exists(os.path.join(args.output, name)) and not args.overwrite:
            _fail(f"{os.path.join(args.output, name)}: exists (use --overwrite)")


def _client(args):
    from distributed import Client, LocalCluster
    if args.scheduler:
        return Client(args.scheduler, timeout="30s"), None
    cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                           dashboard_address=None)
    return Client(cluster), cluster


def _dashboard(client):
    try:
        import bokeh  # noqa: F401  # the dashboard's one extra dependency
        return client.dashboard_link
    except ImportError:
        return "none (it needs bokeh, which Debian 12 does not package)"


def _capture(client, args, out):
    from distributed import as_completed
    shards = [os.path.join(out, "shards", f"s{i}") for i in range(1, args.shards + 1)]
    futures = [client.submit(capture_shard, os.path.abspath(args.scene), shard, i, args.shards,
                             args.capture_options, key=f"capture-shard-{i}-of-{args.shards}",
                             pure=False)
               for i, shard in enumerate(shards, start=1)]
    for done, future in enumerate(as_completed(futures), start=1):
        index, seconds, host = future.result()  # raises the task's error
        print(f"cluster: [{done}/{args.shards}] shard {index}/{args.shards} rendered in "
              f"{seconds:.1f} s on {host}", flush=True)
    return shards


def _reconstruct(client, args, dataset, out):
    """The model: one task for a scene fit; otherwise the plan, a task per part, and the join.
    Returns the seconds the reconstruction tasks took between them."""
    from distributed import as_completed
    model = os.path.join(out, "model.lumitree")
    if args.method in _scene_fit_methods():
        seconds = client.submit(reconstruct, dataset, model, args.method, key="reconstruct",
                                pure=False).result()
        print(f"cluster: {args.method} fits the whole scene at once: one task, {seconds:.1f} s",
              flush=True)
        return model
    folder = os.path.join(out, "parts")
    os.makedirs(folder, exist_ok=True)
    plan = os.path.join(folder, "plan.json")
    count = client.submit(partition, dataset, plan, args.parts, key="partition",
                          pure=False).result()
    print(f"cluster: planned {count} parts in {plan}", flush=True)
    parts = [os.path.join(folder, f"p{i}.part") for i in range(1, count + 1)]
    futures = [client.submit(reconstruct_part, dataset, plan, i, part, args.method,
                             key=f"reconstruct-part-{i}-of-{count}", pure=False)
               for i, part in enumerate(parts, start=1)]
    for done, future in enumerate(as_completed(futures), start=1):
        index, seconds, host = future.result()
        print(f"cluster: [{done}/{count}] part {index}/{count} fitted in {seconds:.1f} s on "
              f"{host}", flush=True)
    client.submit(join, plan, parts, model, key="join", pure=False).result()
    return model


def _remove_partials(folder):
    """What killed attempts left: hidden .NAME.partial-* folders, never read by any step."""
    if not os.path.isdir(folder):
        return
    for name in os.listdir(folder):
        if name.startswith(".") and ".partial-" in name:
            shutil.rmtree(os.path.join(folder, name), ignore_errors=True)


def main(argv):
    args = _parse(argv)
    _check(args)
    out = os.path.abspath(args.output)
    os.makedirs(os.path.join(out, "shards"), exist_ok=True)
    client, cluster = _client(args)
    try:
        print(f"cluster: scheduler {client.scheduler.address}, "
              f"{len(client.scheduler_info()['workers'])} workers; dashboard {_dashboard(client)}",
              flush=True)
        t0 = time.perf_counter()
        shards = _capture(client, args, out)
        dataset = client.submit(merge_shards, shards, os.path.join(out, "dataset"),
                                key="merge", pure=False).result()
        print(f"cluster: merged {len(shards)} shards into {dataset}", flush=True)
        model = _reconstruct(client, args, dataset, out)
        print(f"cluster: reconstructed {model} ({args.method}); {time.perf_counter() - t0:.1f} s "
              "in all", flush=True)
    except TaskError as e:
        _fail(str(e))
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
        _remove_partials(os.path.join(out, "shards"))
        _remove_partials(out)


if __name__ == "__main__":
    main(sys.argv[1:])
