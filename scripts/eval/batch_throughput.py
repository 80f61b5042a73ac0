#!/usr/bin/env python3
"""aam25d-batch's throughput on this machine, and its projection to a cluster (issue 42).

Times, in one run: aam25d-fit over the inputs (one process, the baseline), aam25d-batch with a
local cluster of 1 worker and of 2, each REPS times (medians), and the scheduler's own cost per
task (no-op tasks on 2 workers). From the measured cost of a task and the scheduler's per-task
cost it projects the throughput of N hosts and the crossover where the scheduler, not the
workers, limits it.

usage: PYTHONPATH=build/python scripts/eval/batch_throughput.py --model M [--reps 3]
           [--chunk 8] [--noop-tasks 2000] INPUT...
"""
import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
BIN = os.environ.get("AAM25D_TOOLS_DIR", os.path.join(HERE, "..", "..", "build", "bin"))


def timed(cmd):
    t0 = time.monotonic()
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit("failed: %s\n%s" % (" ".join(cmd), r.stderr))
    return time.monotonic() - t0, r.stdout


def scheduler_cost_per_task(n_tasks):
    """Seconds per no-op task through a 2-worker local cluster: the scheduler's and the
    transport's share of every task."""
    from distributed import Client, LocalCluster, wait  # noqa: PLC0415
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, Client(cluster) as client:
        client.submit(int, 0).result()
        t0 = time.monotonic()
        wait(client.map(int, range(n_tasks), pure=False))
        return (time.monotonic() - t0) / n_tasks


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--model", required=True)
    p.add_argument("--reps", type=int, default=3)
    p.add_argument("--chunk", type=int, default=8)
    p.add_argument("--noop-tasks", type=int, default=2000)
    p.add_argument("inputs", nargs="+")
    a = p.parse_args()
    tmp = tempfile.mkdtemp(prefix="aam25d-batch-throughput-")
    try:
        times = {"fit": [], 1: [], 2: []}
        fits = 0
        for rep in range(a.reps):
            out = os.path.join(tmp, "fit%d" % rep)
            t, stdout = timed([os.path.join(BIN, "aam25d-fit"), "--model", a.model, *a.inputs,
                               "-o", out, "--quiet"])
            times["fit"].append(t)
            fits = int(re.search(r"(\d+) images or frames", stdout).group(1))
            for workers in (1, 2):
                out = os.path.join(tmp, "batch%d-%d" % (workers, rep))
                t, _ = timed([os.path.join(BIN, "aam25d-batch"), "--model", a.model,
                              "--workers", str(workers), "--chunk", str(a.chunk), "--quiet",
                              *a.inputs, "-o", out])
                times[workers].append(t)
        med = {k: statistics.median(v) for k, v in times.items()}
        overhead = scheduler_cost_per_task(a.noop_tasks)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    tasks = -(-fits // a.chunk)
    print("%d images, %d tasks of %d, %d reps, medians (wall clock, cluster start included):"
          % (fits, tasks, a.chunk, a.reps))
    print("  aam25d-fit, one process: %.2f s (%.1f ms per image)"
          % (med["fit"], 1000 * med["fit"] / fits))
    for w in (1, 2):
        print("  aam25d-batch, %d worker%s: %.2f s (%.1f ms per image), x%.2f aam25d-fit's time"
              % (w, "" if w == 1 else "s", med[w], 1000 * med[w] / fits, med[w] / med["fit"]))
    print("  2 workers / 1 worker: x%.2f the time (throughput x%.2f)"
          % (med[2] / med[1], med[1] / med[2]))
    print("  scheduler cost per task (%d no-op tasks, 2 workers): %.2f ms"
          % (a.noop_tasks, 1000 * overhead))
    # A task's cost on one core: aam25d-fit's time per image times the chunk.
    task_s = a.chunk * med["fit"] / fits
    crossover = task_s / overhead
    print("projection: a task costs %.2f s of one core; the scheduler dispatches at most "
          "%.0f tasks per second, so throughput grows with the workers up to about %.0f "
          "concurrently busy cores (%.0f hosts of 16 cores), beyond which the scheduler "
          "dominates; larger --chunk moves the crossover up in proportion"
          % (task_s, 1 / overhead, crossover, crossover / 16))
    for hosts in (1, 4, 16, 64):
        cores = 16 * hosts
        rate = min(cores / task_s, 1 / overhead) * a.chunk
        print("  %3d hosts x 16 cores: %.0f images per second" % (hosts, rate))


if __name__ == "__main__":
    main()
