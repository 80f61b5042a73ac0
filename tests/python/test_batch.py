"""aam25d-batch on a real Dask cluster (ctest python_batch): a scheduler and two worker processes
on the loopback address fit a batch of images and a video while one worker is killed; the results
are aam25d-fit's, nothing lost and nothing twice. Also the rerun that skips finished tasks, and
the refusals: an unreachable scheduler, a model the workers cannot read, an input that fails."""
import glob
import json
import os
import shutil
import subprocess
import time

import pytest

MODEL = os.environ["AAM25D_FIT_MODEL"]
TOOLS = os.environ["AAM25D_TOOLS_DIR"]
DATA = os.environ.get("AAM25D_DATA") or os.environ.get("AAM25D_DEFAULT_SHARED_DATA", "")
CAPTURES = os.path.join(os.path.dirname(MODEL), "cap", "faces", "cam1")
VIDEO = os.path.join(DATA, "talking-face", "franck.mp4")
FRAMES = 80
# The fixture model's camera is not franck.mp4's: a pinhole of this focal length, as a user
# without a calibration would fit it.
FIT_OPTIONS = ["--frames", str(FRAMES), "--focal", "900"]
BATCH = os.path.join(TOOLS, "aam25d-batch")

distributed = pytest.importorskip("distributed")
from dask_cluster import Cluster  # noqa: E402


def images(n):
    return sorted(glob.glob(os.path.join(CAPTURES, "face_*.png")))[:n]


def run_fit(out, inputs):
    subprocess.run([os.path.join(TOOLS, "aam25d-fit"), "--model", MODEL, *inputs, "-o", out,
                    "--quiet", *FIT_OPTIONS], check=True, capture_output=True)


def batch(out, inputs, *options, fit_options=FIT_OPTIONS, **kw):
    return subprocess.run([BATCH, "--model", MODEL, *options, *inputs, "-o", out, "--",
                           *fit_options], capture_output=True, text=True, **kw)


def record(path):
    """A JSON record without what differs from run to run (the time) or by how the input was
    named (the batch names it by its absolute path)."""
    r = json.load(open(path))
    for k in ("time_ms", "image", "video"):
        r.pop(k, None)
    for f in r.get("frames", []):
        f.pop("time_ms", None)
        f.pop("image", None)
    r.pop("summary", None)  # mean_time_ms
    return r


def assert_same_outputs(out, ref):
    names = sorted(os.listdir(ref))
    assert sorted(n for n in os.listdir(out) if n != ".aam25d-batch") == names
    for name in names:
        if name.endswith(".pts"):
            assert open(os.path.join(out, name), "rb").read() == \
                open(os.path.join(ref, name), "rb").read(), name
        elif name.endswith(".json"):
            assert record(os.path.join(out, name)) == record(os.path.join(ref, name)), name
        elif name.endswith("_pts"):
            frames = sorted(os.listdir(os.path.join(ref, name)))
            assert sorted(os.listdir(os.path.join(out, name))) == frames
            for f in frames:
                assert open(os.path.join(out, name, f), "rb").read() == \
                    open(os.path.join(ref, name, f), "rb").read(), f


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """aam25d-fit's outputs, one process, of 12 images and FRAMES frames of the video."""
    if not os.path.exists(VIDEO):
        pytest.skip("no talking-face video (../shared/data)")
    ref = str(tmp_path_factory.mktemp("ref"))
    run_fit(ref, images(12) + [VIDEO])
    return ref


def test_killed_worker_loses_nothing_and_the_rerun_skips(reference, tmp_path):
    cluster = Cluster(str(tmp_path), 2)
    out = str(tmp_path / "out")
    try:
        proc = subprocess.Popen(
            [BATCH, "--model", MODEL, "--scheduler-file", cluster.file, "--chunk", "3",
             *images(12), VIDEO, "-o", out, "--", *FIT_OPTIONS],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        # Kill the worker that tracks the video once it is some frames in.
        log = os.path.join(out, "franck.frames.jsonl")
        deadline = time.monotonic() + 120
        while not (os.path.exists(log) and open(log).read().count("\n") >= 10):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.02)
        tracking = [w for w, keys in cluster.client.processing().items()
                    if any(str(k).startswith("aam25d-video-") for k in keys)]
        assert len(tracking) == 1
        pid = cluster.kill_worker(tracking[0])
        frames_at_kill = open(log).read().count("\n")
        print("killed %s (pid %d) at %d of %d frames" % (tracking[0], pid, frames_at_kill, FRAMES))
        stdout, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, stderr
        assert frames_at_kill < FRAMES  # killed mid-video
        assert "13 inputs, %d images or frames" % (12 + FRAMES) in stdout
        assert_same_outputs(out, reference)
        frames = json.load(open(os.path.join(out, "franck.json")))["frames"]
        assert [f["frame"] for f in frames] == list(range(FRAMES))  # none lost, none twice
        assert not [n for n in os.listdir(out) if n.startswith(".") and n != ".aam25d-batch"]

        # The rerun finds every task done; with one worker left it fits nothing.
        again = batch(out, images(12) + [VIDEO], "--scheduler-file", cluster.file,
                      "--chunk", "3", timeout=120)
        assert again.returncode == 0, again.stderr
        assert "5 tasks (5 skipped: done before)" in again.stdout
        assert_same_outputs(out, reference)
    finally:
        cluster.close()


def test_local_cluster_equals_aam25d_fit(reference, tmp_path):
    out = str(tmp_path / "out")
    r = batch(out, images(12) + [VIDEO], "--workers", "2", "--send-model", timeout=300)
    assert r.returncode == 0, r.stderr
    assert "on 2 workers" in r.stdout
    assert_same_outputs(out, reference)


def assert_same_tree(out, ref):
    """Every file of a rig's outputs as aam25d-fit's: the .pts byte for byte, the records
    without their times and paths."""
    names = sorted(os.path.relpath(os.path.join(d, f), ref)
                   for d, _, files in os.walk(ref) for f in files)
    assert names == sorted(os.path.relpath(os.path.join(d, f), out)
                           for d, _, files in os.walk(out) for f in files)
    assert any(n.endswith(".pts") for n in names) and any(n.endswith(".json") for n in names)
    for name in names:
        a, b = os.path.join(out, name), os.path.join(ref, name)
        if name.endswith(".pts"):
            assert open(a, "rb").read() == open(b, "rb").read(), name
        elif name.endswith(".json"):
            ra, rb = json.load(open(a)), json.load(open(b))
            for r in (ra, rb):
                r.pop("time_ms", None)
                r.pop("image", None)
                for v in r.get("views", []):
                    v.pop("image", None)
            assert ra == rb, name


def test_rig_sessions_are_aam25d_fits_and_the_rerun_skips_them(tmp_path):
    """Two sessions of the fixture's calibrated rig (its cam1 and cam2 folders), each one task
    written to OUT/NAME: aam25d-fit --calib's files for the same views."""
    rig = os.path.join(os.path.dirname(MODEL), "cap", "rig_truth.yml")
    cam2 = os.path.join(os.path.dirname(CAPTURES), "cam2")
    options = ["--init", "landmarks"]
    ref = str(tmp_path / "ref")
    subprocess.run([os.path.join(TOOLS, "aam25d-fit"), "--model", MODEL, "--calib", rig,
                    "--views", CAPTURES, cam2, "-o", ref, "--quiet", *options], check=True,
                   capture_output=True)
    out = str(tmp_path / "out")
    sessions = ["--rig", "first=%s,%s" % (CAPTURES, cam2), "--rig", "%s,%s" % (CAPTURES, cam2)]
    r = batch(out, [], "--workers", "2", "--calib", rig, *sessions, fit_options=options,
              timeout=300)
    assert r.returncode == 0, r.stderr
    assert sorted(os.listdir(out)) == [".aam25d-batch", "cam1", "first"]
    for name in ("first", "cam1"):
        assert_same_tree(os.path.join(out, name), ref)
    again = batch(out, [], "--workers", "2", "--calib", rig, *sessions, fit_options=options,
                  timeout=300)
    assert again.returncode == 0, again.stderr
    assert "(2 skipped: done before)" in again.stdout, again.stdout
    # Refusals: a session without the rig, two sessions of one name, one view, no rig file.
    r = batch(out, [], "--rig", "%s,%s" % (CAPTURES, cam2), fit_options=options)
    assert r.returncode == 2 and "--calib" in r.stderr, r.stderr
    r = batch(out, [], "--calib", rig, "--rig", "x=%s,%s" % (CAPTURES, cam2), "--rig",
              "x=%s,%s" % (cam2, CAPTURES), fit_options=options)
    assert r.returncode == 2 and "named 'x'" in r.stderr, r.stderr
    r = batch(out, [], "--calib", rig, "--rig", CAPTURES, fit_options=options)
    assert r.returncode == 2 and "two or more views" in r.stderr, r.stderr
    r = batch(out, [], "--calib", str(tmp_path / "none.yml"), "--rig",
              "%s,%s" % (CAPTURES, cam2), fit_options=options)
    assert r.returncode == 1 and "no such rig calibration file" in r.stderr, r.stderr
    r = batch(out, [], "--calib", rig, "--rig", "%s,%s" % (CAPTURES, tmp_path / "nowhere"),
              fit_options=options)
    assert r.returncode == 1 and "nowhere: no such image folder or video" in r.stderr, r.stderr


def test_unreachable_scheduler_is_an_error_within_its_timeout(tmp_path):
    t0 = time.monotonic()
    r = batch(str(tmp_path / "out"), images(1), "--scheduler", "tcp://127.0.0.1:9",
              "--connect-timeout", "2", timeout=60)
    assert r.returncode == 1
    assert "cannot reach the scheduler at tcp://127.0.0.1:9 within 2 s" in r.stderr
    assert time.monotonic() - t0 < 30
    assert not os.path.exists(tmp_path / "out")


def test_a_model_the_workers_cannot_read_stops_the_batch(tmp_path):
    bad = tmp_path / "truncated.aam25d"
    bad.write_bytes(open(MODEL, "rb").read()[:4096])
    out = tmp_path / "out"
    r = subprocess.run([BATCH, "--model", str(bad), "--workers", "1", *images(2), "-o",
                        str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 1
    assert "the model cannot be fitted" in r.stderr and str(bad) in r.stderr, r.stderr
    assert not os.path.exists(out)


def test_an_input_that_fails_is_named_and_the_rest_completes(tmp_path):
    folder = tmp_path / "in"
    folder.mkdir()
    for p in images(3):
        shutil.copy(p, folder)
    (folder / "broken.png").write_bytes(b"not a png")
    out = tmp_path / "out"
    r = batch(str(out), [str(folder)], "--workers", "1", fit_options=[], timeout=120)
    assert r.returncode == 1
    assert "broken.png" in r.stderr, r.stderr
    assert sorted(n for n in os.listdir(out) if n.endswith(".pts")) == \
        ["face_000.pts", "face_001.pts", "face_002.pts"]
    # The chunk that held it has no marker: a rerun fits it again (and fails again).
    assert not os.path.exists(out / ".aam25d-batch")


def test_usage_errors(tmp_path):
    r = batch(str(tmp_path / "o"), images(1), fit_options=["--model", MODEL])
    assert r.returncode == 2 and "aam25d-batch's own option" in r.stderr
    r = batch(str(tmp_path / "o"), images(1), fit_options=["--algorithm", "nonsense"])
    assert r.returncode == 2 and "unknown algorithm 'nonsense'" in r.stderr, r.stderr
    r = batch(str(tmp_path / "o"), images(1), "--scheduler", "tcp://x:1", "--workers", "2")
    assert r.returncode == 2
