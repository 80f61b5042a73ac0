"""aam25d on a Dask cluster: aam25d-batch, the batch fit of folders of images and videos.

The client expands the inputs as aam25d-fit does and cuts them into tasks: one task per video
(its frames are tracked, each from the one before, so a video is never split), and one per chunk
of images. Each worker keeps an aam25d.FitSession per model and options, so it reads the model
once, and the task writes aam25d-fit's own files to OUT as each image or frame finishes
(atomically, by aam25d-fit's code). What travels: paths, not pixels; the workers read the inputs
and write OUT on storage they share with the client. The model travels as a path (default) or,
with --send-model, as its bytes, sent once to every worker (a worker plugin).

A worker that dies mid-task loses nothing: Dask runs the task again elsewhere; its images are
fitted again into the same files, and its video continues from the frames its log holds, by
aam25d-fit --resume's rules, so the frames equal one uninterrupted run's. A finished task leaves a
marker in OUT/.aam25d-batch/, so a rerun of the same batch skips it.
"""
import argparse
import glob
import hashlib
import json
import logging
import os
import sys
import threading
import time

import aam25d

MARKER_DIR = ".aam25d-batch"
DEFAULT_CHUNK = 8
DEFAULT_CONNECT_TIMEOUT_S = 10.0

USAGE = """\
aam25d-batch --model MODEL [options] INPUT... -o OUT [-- FIT_OPTIONS...]
aam25d-batch --model MODEL --calib RIG.yml --rig [NAME=]VIEW,VIEW[,...] [--rig ...] [INPUT...]
             -o OUT [-- FIT_OPTIONS...]

Fits images, folders of images and videos as Dask tasks, on a running cluster (--scheduler,
--scheduler-file) or on a local one of this machine's cores (default). OUT holds the files
aam25d-fit writes, with the same landmarks. FIT_OPTIONS, after --, are aam25d-fit's (e.g.
-- --algorithm ersfa --overlay); --model, -o, --resume, --calib and devices are not among them.
Each --rig is one session of a calibrated rig (one image folder or video per camera, camera 1
first, as aam25d-fit --calib RIG --views takes them), fitted as one task into OUT/NAME (NAME:
the first view's name without its extension, unless given).
"""


# ---------------------------------------------------------------------------------------------
# The worker's side: sessions, the sent model, the task.

_sessions_lock = threading.Lock()
_idle_sessions = {}  # (model path, out dir, options) -> [FitSession] not in use
_sent_models = {}  # sha256 -> this worker's copy of a model sent as bytes


class ModelUnreadable(Exception):
    """A worker could not read the model, or the options cannot fit it: every task would fail
    the same way, so the batch stops."""


def _worker_name():
    try:
        from distributed import get_worker  # noqa: PLC0415
        return get_worker().address
    except (ImportError, ValueError):
        return "pid %d" % os.getpid()


def _model_path(model):
    kind, value = model
    if kind == "path":
        return value
    path = _sent_models.get(value)
    if path is None:
        raise ModelUnreadable("worker %s: the model's bytes (sha256 %s) did not reach it"
                              % (_worker_name(), value[:12]))
    return path


_allocator_set = False


def _keep_freed_memory_for_reuse():
    """Dask's nanny starts workers with MALLOC_TRIM_THRESHOLD_=65536 (its pre-spawn-environ),
    which also freezes glibc's mmap threshold at 128 KiB: each of a fit's large temporaries is
    then mapped afresh and its pages faulted in, iteration after iteration (measured: 240 ms per
    IMM image against aam25d-fit's 85 ms). Back to glibc's own ceiling for both, once per
    process, so a worker fits at aam25d-fit's speed."""
    global _allocator_set
    if _allocator_set or not sys.platform.startswith("linux"):
        return
    _allocator_set = True
    try:
        import ctypes  # noqa: PLC0415
        libc = ctypes.CDLL("libc.so.6")
    except OSError:
        return
    m_trim_threshold, m_mmap_threshold = -1, -3  # glibc's malloc.h
    mmap_max = 32 << 20  # DEFAULT_MMAP_THRESHOLD_MAX on 64-bit
    libc.mallopt(m_mmap_threshold, mmap_max)
    libc.mallopt(m_trim_threshold, 2 * mmap_max)


def _acquire_session(model, out_dir, options):
    _keep_freed_memory_for_reuse()
    path = _model_path(model)
    key = (path, out_dir, tuple(options))
    with _sessions_lock:
        idle = _idle_sessions.setdefault(key, [])
        if idle:
            return key, idle.pop()
    try:
        session = aam25d.FitSession(["--model", path, "-o", out_dir] + list(options))
    except (aam25d.Error, ValueError) as e:
        raise ModelUnreadable("worker %s: %s" % (_worker_name(), e)) from None
    return key, session


def _release_session(key, session):
    with _sessions_lock:
        _idle_sessions[key].append(session)


def _add_counts(total, counts):
    for k, v in counts.items():
        total[k] = total.get(k, 0) + v


def load_model_on_worker(model, out_dir, options):
    """Reads the model and checks the options on this worker now (the batch's start), keeping the
    session for its tasks. Returns None, or what went wrong."""
    try:
        key, session = _acquire_session(model, out_dir, options)
    except ModelUnreadable as e:
        return str(e)
    _release_session(key, session)
    return None


def fit_task(model, out_dir, options, kind, paths, rig=None):
    """One task: a video, a rig's views (rig = (rig file, output folder)), or a chunk of images
    fitted one by one (one that fails is reported by name; the others are fitted). Returns
    {"counts", "failed": [[path, message]]}."""
    key, session = _acquire_session(model, out_dir, options)
    counts, failed = {}, []
    try:
        if kind == "rig":
            try:
                _add_counts(counts, session.fit_rig(rig[0], paths, rig[1]))
            except aam25d.Error as e:
                failed.append([",".join(paths), str(e)])
        elif kind == "video":
            try:
                _add_counts(counts, session.fit_video(paths[0]))
            except aam25d.Error as e:
                failed.append([paths[0], str(e)])
        else:
            for path in paths:
                try:
                    _add_counts(counts, session.fit_images([path]))
                except aam25d.Error as e:
                    failed.append([path, str(e)])
    finally:
        _release_session(key, session)
    return {"counts": counts, "failed": failed}


def _sent_model_plugin(data, sha):
    """A worker plugin that holds the model's bytes: every worker, one that joins later too,
    writes them once to its local directory (atomically) and fits from that copy."""
    from distributed import WorkerPlugin  # noqa: PLC0415

    class SentModel(WorkerPlugin):
        name = "aam25d-model-" + sha[:16]

        def __init__(self):
            self.data, self.sha = data, sha

        def setup(self, worker):
            path = os.path.join(worker.local_directory, "aam25d-model-%s.aam25d" % self.sha[:16])
            if not os.path.exists(path):
                tmp = path + ".tmp-%d" % os.getpid()
                with open(tmp, "wb") as f:
                    f.write(self.data)
                os.replace(tmp, path)
            # This class travels by value (cloudpickle): the module's own table, not a copy.
            import aam25d_dask  # noqa: PLC0415
            aam25d_dask._sent_models[self.sha] = path

    return SentModel()


# ---------------------------------------------------------------------------------------------
# The client's side.

class BatchError(Exception):
    """A batch that cannot run (exit status 1), said for the user."""


class BatchUsageError(BatchError):
    """Options that do not go together (exit status 2, as aam25d-fit's usage errors)."""


def parse_args(argv):
    fit_options = []
    if "--" in argv:
        i = argv.index("--")
        argv, fit_options = argv[:i], argv[i + 1:]
    p = argparse.ArgumentParser(prog="aam25d-batch", usage=USAGE, add_help=True)
    p.add_argument("inputs", nargs="*", metavar="INPUT",
                   help="image files, folders of images, video files")
    p.add_argument("--model", required=True, help="the model file (aam25d-build)")
    p.add_argument("-o", "--output", required=True, dest="out", help="the output folder")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="a running Dask scheduler (tcp://host:8786, tls://...)")
    where.add_argument("--scheduler-file", metavar="F",
                       help="a running scheduler's file (dask-scheduler --scheduler-file F)")
    p.add_argument("--workers", type=int, default=0,
                   help="the local cluster's worker processes (default: this machine's cores)")
    p.add_argument("--calib", metavar="RIG",
                   help="the calibrated rig of the --rig sessions (aam25d-calib's file)")
    p.add_argument("--rig", action="append", default=[], metavar="[NAME=]VIEW,VIEW",
                   help="one rig session: its views, camera 1 first, fitted at once into "
                        "OUT/NAME (repeatable)")
    p.add_argument("--chunk", type=int, default=DEFAULT_CHUNK,
                   help="images per task (default %d)" % DEFAULT_CHUNK)
    p.add_argument("--send-model", action="store_true",
                   help="send the model's bytes to every worker once (default: the workers "
                        "read the --model path themselves)")
    p.add_argument("--connect-timeout", type=float, default=DEFAULT_CONNECT_TIMEOUT_S,
                   metavar="S", help="seconds to reach the scheduler (default %g)"
                   % DEFAULT_CONNECT_TIMEOUT_S)
    p.add_argument("--quiet", action="store_true", help="no progress, only the summary")
    p.add_argument("--version", action="version", version="aam25d-batch " + aam25d.__version__)
    args = p.parse_args(argv)
    if args.chunk < 1:
        p.error("--chunk must be at least 1")
    if args.rig and not args.calib:
        p.error("--rig needs the rig's calibration (--calib RIG)")
    if args.calib and not args.rig:
        p.error("--calib is the rig of the --rig sessions, and none is given")
    if not args.inputs and not args.rig:
        p.error("give inputs (images, folders, videos) or --rig sessions")
    args.rig_sessions = _rig_sessions(p, args.rig)
    if args.workers < 0:
        p.error("--workers must be at least 1 (0: this machine's cores)")
    if args.workers and (args.scheduler or args.scheduler_file):
        p.error("--workers sizes the local cluster; a running one has its own workers")
    for o in fit_options:
        if o in ("--model", "-o", "--output"):
            p.error("%s is aam25d-batch's own option: give it before --" % o)
    args.fit_options = fit_options
    return args


def _rig_sessions(parser, specs):
    """[(name, [views])] of the --rig options, each name once."""
    sessions = []
    for spec in specs:
        name, _, views = spec.partition("=") if "=" in spec.split(",")[0] else ("", "", spec)
        views = views.split(",")
        if len(views) < 2 or any(not v for v in views):
            parser.error("--rig %s: give two or more views, comma-separated ('-' for a camera "
                         "without one)" % spec)
        name = name or os.path.splitext(os.path.basename(views[0].rstrip("/")))[0]
        if not name or "/" in name or name in (".", ".."):
            parser.error("--rig %s: '%s' cannot name an output folder" % (spec, name))
        if name in [n for n, _ in sessions]:
            parser.error("two --rig sessions are named '%s': name them (--rig NAME=VIEW,...)"
                         % name)
        sessions.append((name, [v if v == "-" else os.path.abspath(v) for v in views]))
    return sessions


def _path_identity(path):
    """A file's identity, or a folder's: its files' (what a rig's image folder holds)."""
    if os.path.isdir(path):
        return [path] + [_file_identity(os.path.join(path, n)) for n in sorted(os.listdir(path))]
    return _file_identity(path)


def _file_identity(path):
    st = os.stat(path)
    return [path, st.st_size, st.st_mtime_ns]


def _model_identity(args, model):
    if model[0] == "bytes":
        return ["sha256", model[1]]
    try:
        return _file_identity(model[1])
    except OSError:  # the workers' path, not the client's: known by its name alone
        return [model[1]]


def make_tasks(inputs, chunk, identity, rig=None, rig_sessions=()):
    """Rig sessions and videos first (the longest tasks), then the images in chunks, each with
    the hash of what its results depend on: the model, the options, the rig, its input files as
    they are now."""
    videos = [[i["path"]] for i in inputs if i["video"]]
    images = [i["path"] for i in inputs if not i["video"]]
    groups = [("rig", views, name) for name, views in rig_sessions]
    groups += [("video", v, None) for v in videos]
    groups += [("images", images[k:k + chunk], None) for k in range(0, len(images), chunk)]
    tasks = []
    for kind, paths, name in groups:
        what = [_path_identity(p) if p != "-" else p for p in paths]
        if kind == "rig":
            what = [_file_identity(rig), name] + what
        key = json.dumps([aam25d.__version__, identity, kind, what])
        digest = hashlib.sha256(key.encode()).hexdigest()[:24]
        tasks.append({"kind": kind, "paths": paths, "id": digest, "name": name})
    return tasks


def _write_marker(out, task, result):
    folder = os.path.join(out, MARKER_DIR)
    os.makedirs(folder, exist_ok=True)
    path = os.path.join(folder, task["id"] + ".json")
    tmp = path + ".tmp-%d" % os.getpid()
    with open(tmp, "w") as f:
        json.dump({"kind": task["kind"], "inputs": task["paths"], "counts": result["counts"]}, f)
    os.replace(tmp, path)


def _read_marker(out, task):
    try:
        with open(os.path.join(out, MARKER_DIR, task["id"] + ".json")) as f:
            return {"counts": json.load(f)["counts"], "failed": []}
    except (OSError, ValueError, KeyError):
        return None


def _remove_temporaries(out, inputs, rig_names=()):
    """What a killed worker left half-written of an image's outputs, or in a rig session's
    folder (common/atomic_file.h names them .NAME.tmp-...); a video's run removes its own when
    it continues. Every task is over, so none is being written."""
    left = []
    for i in inputs:
        left += glob.glob(os.path.join(glob.escape(out), "." + glob.escape(i["stem"]) + "*"))
    for name in rig_names:
        for folder, _, files in os.walk(os.path.join(out, name)):
            left += [os.path.join(folder, f) for f in files if f.startswith(".")]
    for path in left:
        if ".tmp" in os.path.basename(path):
            try:
                os.remove(path)
            except OSError:
                pass


class Progress:
    """A bar on a terminal, a log line per task otherwise."""

    def __init__(self, total, quiet):
        self.total, self.done, self.quiet = total, 0, quiet
        self.tty = sys.stderr.isatty()
        self.t0 = time.monotonic()

    def task_done(self, task, result):
        self.done += 1
        if self.quiet:
            return
        if task["kind"] == "rig":
            what = "rig session %s (%d views)" % (task["name"], len(task["paths"]))
        elif task["kind"] == "video":
            what = os.path.basename(task["paths"][0])
        else:
            what = "%d images from %s" % (len(task["paths"]), os.path.basename(task["paths"][0]))
        if result is None:
            state = "failed"
        elif result.get("skipped"):
            state = "skipped (done before)"
        elif result["failed"]:
            state = "done, %d of its inputs failed" % len(result["failed"])
        else:
            state = "done"
        if self.tty:
            width = 30
            filled = width * self.done // max(1, self.total)
            sys.stderr.write("\raam25d-batch [%s%s] %d/%d tasks, %.0f s  "
                             % ("#" * filled, " " * (width - filled), self.done, self.total,
                                time.monotonic() - self.t0))
            if self.done == self.total:
                sys.stderr.write("\n")
        else:
            sys.stderr.write("aam25d-batch: task %d/%d %s: %s\n"
                             % (self.done, self.total, state, what))
        sys.stderr.flush()


def _connect(args):
    """The cluster's client and, for a local cluster, the cluster (closed by the caller)."""
    from distributed import Client, LocalCluster  # noqa: PLC0415
    if args.scheduler_file:
        if not os.path.isfile(args.scheduler_file):
            raise BatchError("%s: no such scheduler file (dask-scheduler --scheduler-file "
                             "writes it)" % args.scheduler_file)
        where = "the scheduler of " + args.scheduler_file
        kwargs = {"scheduler_file": args.scheduler_file}
    elif args.scheduler:
        where = "the scheduler at " + args.scheduler
        kwargs = {"address": args.scheduler}
    else:
        # The workers import aam25d and this module from where this process found them.
        here = [os.path.dirname(os.path.abspath(aam25d.__file__)),
                os.path.dirname(os.path.abspath(__file__))]
        path = os.environ.get("PYTHONPATH", "")
        os.environ["PYTHONPATH"] = os.pathsep.join(here + ([path] if path else []))
        cluster = LocalCluster(n_workers=args.workers or os.cpu_count() or 1,
                               threads_per_worker=1, processes=True, host="127.0.0.1",
                               dashboard_address=None, silence_logs=logging.ERROR)
        return Client(cluster), cluster
    try:
        return Client(timeout=args.connect_timeout, **kwargs), None
    except (OSError, TimeoutError) as e:
        raise BatchError("cannot reach %s within %g s (%s)"
                         % (where, args.connect_timeout, e)) from None


def _summary_line(counts, tasks, skipped, workers, seconds):
    records = counts.get("fits", 0) + counts.get("no_face", 0)
    line = ("aam25d-batch: %d input%s, %d images or frames: %d converged, %d iteration limit, "
            "%d diverged, %d no face"
            % (counts.get("inputs", 0), "" if counts.get("inputs", 0) == 1 else "s", records,
               counts.get("converged", 0), counts.get("iteration_limit", 0),
               counts.get("diverged", 0), counts.get("no_face", 0)))
    if counts.get("fits"):
        line += "; mean %.1f iterations, %.1f ms per fit" % (
            counts["iterations"] / counts["fits"], counts["time_ms"] / counts["fits"])
    if counts.get("videos"):
        line += "; %d re-detections" % counts.get("redetections", 0)
    line += "; %d task%s (%d skipped: done before) on %d worker%s in %.1f s" % (
        tasks, "" if tasks == 1 else "s", skipped, workers, "" if workers == 1 else "s", seconds)
    return line


def run(argv):
    args = parse_args(argv)
    t0 = time.monotonic()
    out = os.path.abspath(args.out)
    try:
        aam25d.check_fit_options(["--model", args.model, "-o", out] + args.fit_options)
    except ValueError as e:
        raise BatchUsageError("the fit options after --: %s" % e) from None
    inputs = (aam25d.fit_inputs([os.path.abspath(p) for p in args.inputs], out)
              if args.inputs else [])
    if args.inputs and not inputs:
        raise BatchError("no images or videos in %s" % " ".join(args.inputs))
    rig = os.path.abspath(args.calib) if args.calib else None
    if rig and not os.path.isfile(rig):
        raise BatchError("%s: no such rig calibration file" % args.calib)
    for name, views in args.rig_sessions:
        for v in views:
            if v != "-" and not os.path.exists(v):
                raise BatchError("--rig %s: %s: no such image folder or video" % (name, v))
    if args.send_model:
        try:
            with open(args.model, "rb") as f:
                data = f.read()
        except OSError as e:
            raise BatchError("%s: cannot read the model (%s)" % (args.model, e.strerror)) from None
        aam25d.load_model(args.model)  # sent only once it reads as a model
        model = ("bytes", hashlib.sha256(data).hexdigest())
    else:
        model = ("path", os.path.abspath(args.model))
    options = ["--quiet"] + args.fit_options  # the workers' own lines would go to their logs
    tasks = make_tasks(inputs, args.chunk, [_model_identity(args, model), args.fit_options], rig,
                       args.rig_sessions)

    progress = Progress(len(tasks), args.quiet)
    counts, failed, skipped = {}, [], 0
    pending = []
    for task in tasks:
        done = _read_marker(out, task)
        if done is None:
            pending.append(task)
            continue
        skipped += 1
        _add_counts(counts, done["counts"])
        progress.task_done(task, dict(done, skipped=True))

    workers = 0
    if pending:
        client, cluster = _connect(args)
        try:
            if model[0] == "bytes":
                client.register_worker_plugin(_sent_model_plugin(data, model[1]))
            # Every worker reads the model now: one that cannot stops the batch before any task.
            problems = [p for p in client.run(load_model_on_worker, model, out, options).values()
                        if p]
            if problems:
                raise BatchError("the model cannot be fitted: " + "; ".join(problems))
            workers = len(client.scheduler_info()["workers"])
            os.makedirs(out, exist_ok=True)
            futures = {}
            for task in pending:
                rig_out = (rig, os.path.join(out, task["name"])) if task["kind"] == "rig" else None
                f = client.submit(fit_task, model, out, options, task["kind"], task["paths"],
                                  rig_out, key="aam25d-%s-%s" % (task["kind"], task["id"]),
                                  pure=False)
                futures[f] = task
            from distributed import as_completed  # noqa: PLC0415
            for f in as_completed(futures):
                task = futures[f]
                try:
                    result = f.result()
                except ModelUnreadable as e:
                    raise BatchError(str(e)) from None
                except Exception as e:  # noqa: BLE001  (a task that killed its workers)
                    names = ([",".join(task["paths"])] if task["kind"] == "rig"
                             else task["paths"])
                    failed += [[p, "%s: %s" % (type(e).__name__, e)] for p in names]
                    progress.task_done(task, None)
                    continue
                _add_counts(counts, result["counts"])
                failed += result["failed"]
                if not result["failed"]:
                    _write_marker(out, task, result)
                progress.task_done(task, result)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
        _remove_temporaries(out, inputs, [name for name, _ in args.rig_sessions])

    print(_summary_line(counts, len(tasks), skipped, workers, time.monotonic() - t0),
          flush=True)
    for path, message in failed:
        print("aam25d-batch: error: %s" % (message if path in message else path + ": " + message),
              file=sys.stderr)
    if failed:
        return 1
    if counts.get("fits", 0) == 0:
        raise BatchError("no face found in any input; outputs are in '%s'" % out)
    return 0


def main(argv=None):
    try:
        return run(sys.argv[1:] if argv is None else argv)
    except (BatchError, aam25d.Error) as e:
        print("aam25d-batch: error: %s" % e, file=sys.stderr)
        return 2 if isinstance(e, BatchUsageError) else 1
    except KeyboardInterrupt:
        print("aam25d-batch: interrupted; finished tasks are kept, a rerun does the rest",
              file=sys.stderr)
        return 130
