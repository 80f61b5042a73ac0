"""aam25d on a Dask cluster: aam25d-build-dask, aam25d-build with its heavy passes as tasks.

The client runs aam25d-build's own code (aam25d.build): the shape sources, the PDM, the base
meshes, the training fits, the model file. Three parts of it run on the workers instead:
- the texture warping: one task per block of training textures (--block, default 256), whose
  result, the block (pixels x textures, float32), stays in its worker's memory (Dask spills it
  to the worker's disk beyond the worker's memory limit) for every pass of that level;
- the texture PCA's passes (builder/texture_blocks.h): one task per block (per block pair for
  the exact method's Gram matrix), each a product of its block with the mean and a small matrix
  that a worker fetches once per pass, the partial results summed pairwise in a fixed tree, so a
  rerun gives the same model whatever the workers' timing;
- the prior weight's held-out fits: one task per chunk of fits of one fold model, the fold
  models' bytes fetched once by every worker that fits them.
The rest (the eigen-decompositions of N x N or sketch-sized matrices, the choice of the modes and
of the weight) stays on the client: builder/texture_pca.cpp and builder/prior_selection.cpp,
the same code as aam25d-build's. So the model equals aam25d-build's to rounding (the sums run in
another order): the same modes to 1e-6 in subspace angle, the same prior weight.

What travels: the training images by path (the workers read them from storage shared with the
client), texture frames and landmarks as small arrays, the blocks' products, the fold models.
A worker that dies loses its blocks: Dask warps them again elsewhere from their images, and a
pass's shared matrices are task results too, so they are made again rather than lost.
"""
import argparse
import hashlib
import os
import sys
import tempfile
import threading
import time
import warnings

import aam25d
import aam25d_dask

DEFAULT_BLOCK = 256
DEFAULT_FITS_PER_TASK = 8

USAGE = """\
aam25d-build-dask [--scheduler ADDRESS | --scheduler-file F | --workers N] [--block N]
                  [--connect-timeout S] [--quiet] BUILD_OPTIONS...

Runs aam25d-build BUILD_OPTIONS... (every option of aam25d-build, e.g. --stereo DIR DIR --calib
RIG.yml -o MODEL) with its texture warping, texture PCA passes and held-out fits as tasks on a
running Dask cluster (--scheduler, --scheduler-file) or a local one of this machine's cores
(default). The model equals aam25d-build's to rounding. The workers read the training images
by the paths the client sees.
"""


# ---------------------------------------------------------------------------------------------
# The worker's side: one block's share of each pass, a chunk of held-out fits.

def warp_block(frame, samples, image_blur, features):
    """(textures float32 pixels x len(samples), how many reached beyond their image)."""
    aam25d_dask._keep_freed_memory_for_reuse()
    return aam25d.warp_textures(frame, samples, image_blur, features)


def block_sum(warped):
    return aam25d.texture_block_sum(warped[0])


def block_cross(warped_row, warped_col, mean):
    return aam25d.texture_block_cross(warped_row[0], warped_col[0], mean)


def block_times(warped, mean, w_rows):
    return aam25d.texture_block_times(warped[0], mean, w_rows)


def block_power_step(warped, mean, q):
    return aam25d.texture_block_power_step(warped[0], mean, q)


def block_projected_gram(warped, mean, q):
    return aam25d.texture_block_projected_gram(warped[0], mean, q)


def block_outside(warped):
    return warped[1]


def block_rows(warped):
    return warped[0].shape[0]


def _identity(x):
    return x


def add(a, b):
    """Two partial sums: arrays, or (array, sum of squares) pairs."""
    if isinstance(a, tuple):
        return (a[0] + b[0], a[1] + b[1])
    return a + b


_fold_files_lock = threading.Lock()
_fold_files = {}  # sha256 of a fold model's bytes -> this worker's file of them


def _fold_model_file(data):
    digest = hashlib.sha256(data).hexdigest()
    with _fold_files_lock:
        path = _fold_files.get(digest)
        if path is None:
            fd, tmp = tempfile.mkstemp(prefix="aam25d-fold-", suffix=".aam25d")
            with os.fdopen(fd, "wb") as f:
                f.write(data)
            _fold_files[digest] = path = tmp
    return path


def held_out_task(model_bytes, fits, weight, options):
    """The landmark RMS of each fit of one fold model under the weight."""
    aam25d_dask._keep_freed_memory_for_reuse()
    return aam25d.held_out_rms(_fold_model_file(model_bytes), fits, weight, options)


def forget_fold_models():
    """Removes this worker's files of fold models (a build's end)."""
    with _fold_files_lock:
        for path in _fold_files.values():
            try:
                os.remove(path)
            except OSError:
                pass
        _fold_files.clear()


# ---------------------------------------------------------------------------------------------
# The client's side: the objects aam25d.build calls.

def _shared(client, value):
    """`value` as a task's result, for the tasks of a pass to depend on: a worker that needs it
    fetches it once, and when the worker holding it dies the scheduler makes it again from the
    task (a scattered value would be lost with its worker, and a broadcast waits for workers
    that have died)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Large object of size")
        return client.submit(_identity, value, pure=False)


def _tree_sum(client, futures):
    """The futures' results added pairwise in a fixed tree, on the workers."""
    level = list(futures)
    while len(level) > 1:
        # Above the blocks' tasks: a sum runs as soon as its two parts exist, so the parts
        # (P x l doubles each) do not pile up on the workers while the blocks are processed.
        nxt = [client.submit(add, level[k], level[k + 1], pure=False, priority=1)
               for k in range(0, len(level) - 1, 2)]
        if len(level) % 2:
            nxt.append(level[-1])
        level = nxt
    return level[0].result()


class Log:
    def __init__(self, quiet):
        self.quiet = quiet
        self.t0 = time.monotonic()

    def __call__(self, text):
        if not self.quiet:
            sys.stderr.write("aam25d-build-dask: %6.1f s  %s\n" % (time.monotonic() - self.t0, text))
            sys.stderr.flush()


class DaskTextureBlocks:
    """One level's training textures, warped by tasks and kept on the workers in blocks; each
    method is one pass of builder/texture_blocks.h's TextureBlocks."""

    def __init__(self, client, frame, samples, image_blur, features, block, log):
        self.client, self.log = client, log
        # Absolute: a worker elsewhere runs in another folder.
        samples = [dict(s, image=os.path.abspath(s["image"])) for s in samples]
        self.n = len(samples)
        self.first = list(range(0, self.n, block))
        self.size = [min(block, self.n - f) for f in self.first]
        self.label = "%d textures of %s, %d blocks" % (self.n, features, len(self.first))
        self.blocks = [client.submit(warp_block, frame, samples[f:f + s], image_blur, features,
                                     pure=False)
                       for f, s in zip(self.first, self.size)]
        self._reads = 0
        self._holders = {}
        self._locate()
        rows = client.gather([self._on_block(k, block_rows) for k in range(len(self.blocks))])
        if len(set(rows)) != 1:
            raise aam25d.Error("the warped texture blocks disagree in size: %s" % sorted(set(rows)))
        self.p = rows[0]
        log("warped " + self.label)

    def count(self):
        return self.n

    def pixels(self):
        return self.p

    def reads(self):
        return self._reads

    def outside_samples(self):
        self._locate()
        return sum(self.client.gather([self._on_block(k, block_outside)
                                       for k in range(len(self.blocks))]))

    def _on_block(self, k, fn, *args):
        """fn(block k, *args) where block k is held: Dask's work stealing would otherwise copy
        blocks to idle workers, and every copy stays there for the level's passes (measured at
        50,000 textures: 2.3-2.5 GB per worker against their share's 0.8 GB). Loosely: where
        its holder is gone, the task runs where the block is made again."""
        holders = self._holders.get(self.blocks[k].key) or None
        return self.client.submit(fn, self.blocks[k], *args, pure=False, workers=holders,
                                  allow_other_workers=True)

    def _locate(self):
        """Where each block is now (a pass's tasks go there), once every block is made."""
        from distributed import wait  # noqa: PLC0415
        wait(self.blocks)
        self._holders = {k: list(v) for k, v in self.client.who_has(self.blocks).items()}

    def _each_block(self, fn, *shared):
        """fn(block, *shared) on every block, `shared` fetched once by each worker."""
        sent = [_shared(self.client, x) for x in shared]
        self._reads += self.n
        self._locate()
        return [self._on_block(k, fn, *sent) for k in range(len(self.blocks))]

    def sum(self):
        self._reads += self.n
        self._locate()
        s = _tree_sum(self.client, [self._on_block(k, block_sum)
                                    for k in range(len(self.blocks))])
        self.log("texture mean of " + self.label)
        return s

    def gram(self, mean):
        import numpy as np  # noqa: PLC0415
        from distributed import as_completed  # noqa: PLC0415
        mean_f = _shared(self.client, mean)
        where = {}
        for i in range(len(self.blocks)):
            for j in range(i, len(self.blocks)):
                f = self.client.submit(block_cross, self.blocks[j], self.blocks[i], mean_f,
                                       pure=False)
                where[f] = (i, j)
                self._reads += self.size[i] + (self.size[j] if j != i else 0)
        # Column-major, as Eigen holds it (no transposed copy on the way in); only the lower
        # triangle is written, so only its pages are touched.
        g = np.zeros((self.n, self.n), order="F")
        for f in as_completed(where):  # each block of G placed as it arrives, then dropped
            i, j = where.pop(f)
            g[self.first[j]:self.first[j] + self.size[j],
              self.first[i]:self.first[i] + self.size[i]] = f.result()
        self.log("texture Gram matrix of " + self.label)
        return g

    def times(self, mean, w, want_sum_squares):
        mean_f = _shared(self.client, mean)
        self._reads += self.n
        self._locate()
        parts = [self._on_block(k, block_times, mean_f, w[f:f + s])
                 for k, (f, s) in enumerate(zip(self.first, self.size))]
        product, sum_squares = _tree_sum(self.client, parts)
        self.log("texture pass (X W, %d columns) of %s" % (w.shape[1], self.label))
        return (product, sum_squares if want_sum_squares else None)

    def power_step(self, mean, q):
        r = _tree_sum(self.client, self._each_block(block_power_step, mean, q))
        self.log("texture power step (%d columns) of %s" % (q.shape[1], self.label))
        return r

    def projected_gram(self, mean, q):
        r = _tree_sum(self.client, self._each_block(block_projected_gram, mean, q))
        self.log("texture projection (%d columns) of %s" % (q.shape[1], self.label))
        return r


class DaskHeldOutFits:
    """The prior selection's held-out fits: per weight, one task per chunk of a fold's fits."""

    def __init__(self, client, fold_models, fits, options, per_task, log):
        self.client, self.options, self.log = client, options, log
        self.n = len(fits)
        self.models = [_shared(client, m) for m in fold_models]
        self.chunks = []  # (fold, indices into fits)
        for fold in range(len(fold_models)):
            mine = [k for k, f in enumerate(fits) if f["fold"] == fold]
            for a in range(0, len(mine), per_task):
                self.chunks.append((fold, mine[a:a + per_task]))
        self.fits = [dict(f, image=os.path.abspath(f["image"])) for f in fits]

    def rms(self, weight):
        futures = [self.client.submit(held_out_task, self.models[fold],
                                      [self.fits[k] for k in idx], weight, self.options,
                                      pure=False)
                   for fold, idx in self.chunks]
        out = [None] * self.n
        for (fold, idx), values in zip(self.chunks, self.client.gather(futures)):
            for k, v in zip(idx, values):
                out[k] = v
        self.log("prior weight %g: %d held-out fits in %d tasks" % (weight, self.n, len(futures)))
        return out


def build(build_args, client, block=DEFAULT_BLOCK, fits_per_task=DEFAULT_FITS_PER_TASK,
          quiet=False):
    """Runs aam25d-build with build_args on the client's cluster; its exit status."""
    log = Log(quiet)

    def texture_blocks(frame, samples, image_blur, features, _block_size):
        return DaskTextureBlocks(client, frame, samples, image_blur, features, block, log)

    def held_out_fits(fold_models, fits, options):
        return DaskHeldOutFits(client, fold_models, fits, options, fits_per_task, log)

    try:
        return aam25d.build(build_args, texture_blocks=texture_blocks,
                            held_out_fits=held_out_fits)
    finally:
        try:
            client.run(forget_fold_models)
        except Exception:  # noqa: BLE001  (a worker gone: its files went with its host's tmp)
            pass


# ---------------------------------------------------------------------------------------------
# The command line.

def parse_args(argv):
    p = argparse.ArgumentParser(prog="aam25d-build-dask", usage=USAGE, add_help=False)
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS")
    where.add_argument("--scheduler-file", metavar="F")
    p.add_argument("--workers", type=int, default=0)
    p.add_argument("--block", type=int, default=DEFAULT_BLOCK)
    p.add_argument("--connect-timeout", type=float,
                   default=aam25d_dask.DEFAULT_CONNECT_TIMEOUT_S)
    p.add_argument("--quiet", action="store_true")
    p.add_argument("-h", "--help", action="store_true")
    p.add_argument("--version", action="store_true")
    args, build_args = p.parse_known_args(argv)
    if args.help:
        sys.stdout.write(USAGE + "\ncluster options:\n"
                         "  --scheduler ADDRESS  a running Dask scheduler (tcp://host:8786, "
                         "tls://...)\n"
                         "  --scheduler-file F   a running scheduler's file\n"
                         "  --workers N          the local cluster's worker processes (default: "
                         "this machine's cores)\n"
                         "  --block N            training textures per block and task (default "
                         "%d;\n                       a task holds about 24 N bytes per texture "
                         "value)\n"
                         "  --connect-timeout S  seconds to reach the scheduler (default %g)\n"
                         "  --quiet              no log lines of the tasks\n\n"
                         % (DEFAULT_BLOCK, aam25d_dask.DEFAULT_CONNECT_TIMEOUT_S))
        sys.stdout.write("aam25d-build's options:\n" + aam25d.build_usage())
        sys.exit(0)
    if args.version:
        print("aam25d-build-dask " + aam25d.__version__)
        sys.exit(0)
    if args.block < 1:
        p.error("--block must be at least 1")
    if args.workers < 0:
        p.error("--workers must be at least 1 (0: this machine's cores)")
    if args.workers and (args.scheduler or args.scheduler_file):
        p.error("--workers sizes the local cluster; a running one has its own workers")
    if not build_args:
        p.error("no aam25d-build options (e.g. --stereo DIR DIR --calib RIG.yml -o MODEL)")
    return args, build_args


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    try:
        args, build_args = parse_args(argv)
        client, cluster = aam25d_dask._connect(args)
        try:
            return build(build_args, client, args.block, quiet=args.quiet)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    except aam25d.UsageError as e:
        print("aam25d-build-dask: error: %s" % e, file=sys.stderr)
        return 2
    except (aam25d_dask.BatchError, aam25d.Error) as e:
        print("aam25d-build-dask: error: %s" % e, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("aam25d-build-dask: interrupted; no model written", file=sys.stderr)
        return 130
