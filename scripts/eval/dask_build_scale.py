#!/usr/bin/env python3
"""The distributed build's texture pass at scale (issue 42): time and peak memory of one level's
texture warping and PCA, in this process (aam25d-build's way) and on a local Dask cluster
(aam25d-build-dask's way), for N textures up to 50,000.

The textures are augmented renders: the fitter fixture's 40 stereo renders (1024 x 768), each
used many times with its landmarks moved by a random similarity (shift up to 2 % of the face's
width, scale 1 +- 2 %, rotation +- 2 degrees), warped into a model level's frame (default the
fixture model's level 2 of 3, 7,989 pixels, the images smoothed for it). Every configuration
runs in a fresh process (and a fresh cluster), so each peak resident memory is its own: the
client's, and each worker's (getrusage on the worker).

usage: PYTHONPATH=build/python scripts/eval/dask_build_scale.py --model M --captures DIR
           [--sizes 2000,8000,50000] [--workers 2] [--level 1] [--out results.json]
"""
import argparse
import glob
import json
import os
import resource
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def read_pts(path):
    rows = []
    with open(path) as f:
        inside = False
        for line in f:
            line = line.strip()
            if line == "{":
                inside = True
            elif line == "}":
                break
            elif inside:
                rows.append([float(v) for v in line.split()])
    return rows


def augmented_samples(captures, n, seed=1):
    import numpy as np  # noqa: PLC0415
    images = sorted(glob.glob(os.path.join(captures, "**", "*.png"), recursive=True))
    base = [(p, np.array(read_pts(os.path.splitext(p)[0] + ".pts"))) for p in images]
    base = [(p, v) for p, v in base if len(v)]
    rng = np.random.default_rng(seed)
    samples = []
    for k in range(n):
        path, v = base[k % len(base)]
        if k < len(base):
            moved = v
        else:
            centre = v.mean(axis=0)
            width = v[:, 0].max() - v[:, 0].min()
            a = np.deg2rad(rng.uniform(-2, 2))
            s = 1 + rng.uniform(-0.02, 0.02)
            r = s * np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
            moved = (v - centre) @ r.T + centre + rng.uniform(-0.02, 0.02, 2) * width
        samples.append({"image": path, "vertices": moved})
    return samples


def one(args):
    """One configuration, in this (fresh) process; prints its JSON line."""
    import aam25d  # noqa: PLC0415
    frame = aam25d.texture_frame(args.model, args.level)
    blur = 0.0
    if args.level >= 0:
        blur = float(args.blur)
    samples = augmented_samples(args.captures, args.n)
    cluster = client = None
    factory = None
    if args.where == "dask":
        sys.path.insert(0, os.path.dirname(aam25d.__file__))
        import aam25d_dask_build  # noqa: PLC0415
        from distributed import Client, LocalCluster  # noqa: PLC0415
        cluster = LocalCluster(n_workers=args.workers, threads_per_worker=1, processes=True,
                               host="127.0.0.1", dashboard_address=None)
        client = Client(cluster)
        log = aam25d_dask_build.Log(quiet=True)

        def factory(frame, samples, image_blur, features, block):
            return aam25d_dask_build.DaskTextureBlocks(client, frame, samples, image_blur,
                                                       features, block, log)
    t0 = time.monotonic()
    model = aam25d.texture_model(frame, samples, blur, "grey", args.method, 256, 0.95, -1,
                                 factory)
    seconds = time.monotonic() - t0
    workers_mib = []
    if client is not None:
        peaks = client.run(lambda: resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
        workers_mib = sorted(v / 1024 for v in peaks.values())
        client.close()
        cluster.close()
    import numpy as np  # noqa: PLC0415
    np.save(args.modes_file, model["modes"])
    print(json.dumps({
        "where": args.where, "n": args.n, "method": model["method"],
        "pixels": int(model["mean"].shape[0]), "modes": int(model["modes"].shape[1]),
        "variance_kept": model["variance_kept"], "sketch": model["sketch_width"],
        "unexplained_bound": model["unexplained_bound"], "seconds": seconds,
        "client_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "workers_mib": workers_mib}), flush=True)


def subspace_sine(a, b):
    import numpy as np  # noqa: PLC0415
    qa, _ = np.linalg.qr(a)
    qb, _ = np.linalg.qr(b)
    k = min(qa.shape[1], qb.shape[1])
    return float(np.linalg.norm(qb[:, :k] - qa @ (qa.T @ qb[:, :k]), 2))


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--model", required=True)
    p.add_argument("--captures", required=True)
    p.add_argument("--sizes", default="2000,8000,50000")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--level", type=int, default=1, help="-1: the finest; else coarse level k")
    p.add_argument("--blur", type=float, default=1.57,
                   help="the level's image smoothing (aam25d-inspect shows it)")
    p.add_argument("--out", default="")
    p.add_argument("--one", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--where", default="local", help=argparse.SUPPRESS)
    p.add_argument("--n", type=int, default=0, help=argparse.SUPPRESS)
    p.add_argument("--method", default="auto", help=argparse.SUPPRESS)
    p.add_argument("--modes-file", default="", help=argparse.SUPPRESS)
    a = p.parse_args()
    if a.one:
        return one(a)
    rows = []
    tmp = os.environ.get("TMPDIR", "/tmp")
    for n in [int(s) for s in a.sizes.split(",")]:
        methods = ["gram", "randomized"] if n <= 8000 else ["randomized"]
        for method in methods:
            modes = {}
            for where in ("local", "dask"):
                modes[where] = os.path.join(tmp, "scale-%s-%s-%d.npy" % (where, method, n))
                cmd = [sys.executable, os.path.abspath(__file__), "--one", "--where", where,
                       "--n", str(n), "--method", method, "--model", a.model, "--captures",
                       a.captures, "--workers", str(a.workers), "--level", str(a.level),
                       "--blur", str(a.blur), "--modes-file", modes[where]]
                r = subprocess.run(cmd, capture_output=True, text=True)
                if r.returncode != 0:
                    sys.exit("failed: %s\n%s" % (" ".join(cmd), r.stderr[-3000:]))
                row = json.loads(r.stdout.strip().splitlines()[-1])
                rows.append(row)
                print(json.dumps(row), flush=True)
            import numpy as np  # noqa: PLC0415
            sine = subspace_sine(np.load(modes["local"]), np.load(modes["dask"]))
            ratio = rows[-1]["seconds"] / rows[-2]["seconds"]
            print("N=%d %s: dask/local time %.2f, subspace sine %.2e" % (n, method, ratio, sine),
                  flush=True)
            rows[-1]["time_ratio_to_local"] = ratio
            rows[-1]["subspace_sine_to_local"] = sine
    if a.out:
        with open(a.out, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
