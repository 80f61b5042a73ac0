"""aam25d-build-dask on a real Dask cluster (ctest python_build_dask): the fixture's stereo
captures built with the texture warping, the PCA passes and the held-out fits as tasks on a
scheduler and two worker processes, one of them killed mid-build, give aam25d-build's model:
the same appearance modes to 1e-6 in subspace angle, the same prior weight, and fits of it land
where the local model's do. Also the randomised PCA on a local cluster, a training image that
does not decode, and the usage errors."""
import glob
import os
import shutil
import subprocess

import numpy as np
import pytest

distributed = pytest.importorskip("distributed")
import aam25d  # noqa: E402
from dask_cluster import Cluster  # noqa: E402

FIXTURE = os.path.dirname(os.environ["AAM25D_FIT_MODEL"])
CAPTURES = os.path.join(FIXTURE, "cap")
TOOLS = os.environ["AAM25D_TOOLS_DIR"]
BUILD_DASK = os.path.join(TOOLS, "aam25d-build-dask")


def stereo_args(captures, out, *more):
    return ["--stereo", os.path.join(captures, "faces", "cam1"),
            os.path.join(captures, "faces", "cam2"), "--calib",
            os.path.join(captures, "rig_truth.yml"), "-o", out, *more]


def build_local(out, *more, captures=CAPTURES):
    subprocess.run([os.path.join(TOOLS, "aam25d-build"), *stereo_args(captures, out, *more)],
                   check=True, capture_output=True)


def subspace_sine(a, b):
    """The sine of the largest principal angle between the column spans of a and b."""
    qa, _ = np.linalg.qr(a)
    qb, _ = np.linalg.qr(b)
    return np.linalg.norm(qb - qa @ (qa.T @ qb), 2)


def fitted_points(model, tmp, images):
    out = os.path.join(tmp, "fit-" + os.path.basename(model))
    subprocess.run([os.path.join(TOOLS, "aam25d-fit"), "--model", model, *images, "-o", out,
                    "--quiet"], check=True, capture_output=True)
    return {os.path.basename(p): np.loadtxt(p, skiprows=3, comments="}")
            for p in sorted(glob.glob(os.path.join(out, "*.pts")))}


def assert_same_model(local_path, cluster_path, tmp):
    local, cluster = aam25d.load_model(local_path), aam25d.load_model(cluster_path)
    assert cluster.appearance_modes.shape == local.appearance_modes.shape
    assert subspace_sine(local.appearance_modes, cluster.appearance_modes) < 1e-6
    assert np.abs(cluster.appearance_mean - local.appearance_mean).max() < 1e-9
    assert cluster.prior_weight == local.prior_weight
    # Every level: fits from the automatic start land where the local model's do.
    images = sorted(glob.glob(os.path.join(CAPTURES, "faces", "cam1", "face_*.png")))[:3]
    a, b = fitted_points(local_path, tmp, images), fitted_points(cluster_path, tmp, images)
    assert sorted(a) == sorted(b) and len(a) == 3
    for name in a:
        assert np.abs(a[name] - b[name]).max() < 1e-3, name


@pytest.fixture(scope="module")
def local_model(tmp_path_factory):
    """aam25d-build's model of the captures, its prior weight chosen by held-out fits."""
    path = str(tmp_path_factory.mktemp("local") / "local.aam25d")
    build_local(path)
    return path


def test_cluster_build_with_a_killed_worker_equals_the_local_build(local_model, tmp_path):
    cluster = Cluster(str(tmp_path), 2)
    out = str(tmp_path / "cluster.aam25d")
    try:
        proc = subprocess.Popen(
            [BUILD_DASK, "--scheduler-file", cluster.file, "--block", "8",
             *stereo_args(CAPTURES, out)],
            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        log, killed = [], None
        for line in proc.stdout:
            log.append(line)
            # After the finest level's Gram pass both workers hold blocks of the level's
            # textures: one of them goes, with its blocks, before the eigen-images' pass.
            if killed is None and "texture Gram matrix" in line:
                holders = cluster.client.has_what()
                victim = max(holders, key=lambda w: len(holders[w]))
                cluster.kill_worker(victim)
                killed = victim
        assert proc.wait() == 0, "".join(log)
        assert killed is not None, "".join(log)
        assert any("prior weight" in line and "held-out fits in" in line for line in log)
        assert len(cluster.client.scheduler_info()["workers"]) == 1
    finally:
        cluster.close()
    assert_same_model(local_model, out, str(tmp_path))


def test_randomized_pca_on_a_local_cluster_equals_the_local_build(tmp_path):
    local, out = str(tmp_path / "local.aam25d"), str(tmp_path / "cluster.aam25d")
    more = ["--texture-pca", "randomized", "--prior", "100"]
    build_local(local, *more)
    r = subprocess.run([BUILD_DASK, "--workers", "2", "--block", "8", "--quiet",
                        *stereo_args(CAPTURES, out, *more)], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "randomised texture PCA (sketch" in r.stdout
    assert_same_model(local, out, str(tmp_path))


def test_a_training_image_that_does_not_decode_is_named_and_nothing_is_written(tmp_path):
    captures = str(tmp_path / "cap")
    shutil.copytree(CAPTURES, captures)
    bad = os.path.join(captures, "faces", "cam2", "face_007.png")
    with open(bad, "w") as f:
        f.write("not an image")
    out = str(tmp_path / "bad.aam25d")
    r = subprocess.run([BUILD_DASK, "--workers", "2", "--quiet",
                        *stereo_args(captures, out)], capture_output=True, text=True)
    assert r.returncode == 1, r.stdout + r.stderr
    assert bad in r.stderr and "cannot read the image" in r.stderr, r.stderr
    assert not os.path.exists(out)


@pytest.mark.parametrize("argv, says", [
    (["--block", "0", "--stereo", "a", "b"], "--block must be at least 1"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1", "--stereo", "a"], "--workers"),
    ([], "no aam25d-build options"),
    (["--stereo", "a", "b", "--calib", "r.yml", "-o", "m", "--frobnicate"],
     "unknown argument '--frobnicate'"),
])
def test_usage_errors(argv, says):
    r = subprocess.run([BUILD_DASK, "--workers", "1", *argv] if "--workers" not in argv
                       else [BUILD_DASK, *argv], capture_output=True, text=True)
    assert r.returncode == 2, r.stdout + r.stderr
    assert says in r.stderr, r.stderr


def test_help_lists_both_option_sets():
    r = subprocess.run([BUILD_DASK, "--help"], capture_output=True, text=True)
    assert r.returncode == 0
    assert "--scheduler-file" in r.stdout and "--texture-pca" in r.stdout
