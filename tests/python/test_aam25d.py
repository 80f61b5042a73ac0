"""The Python module aam25d (python/), run by ctest (python_module) against the fitter tests'
fixture model: the same fit as aam25d-fit, fits on a thread pool, and the refusals."""
import concurrent.futures
import json
import os
import shutil
import subprocess
import time

import numpy as np
import pytest

import aam25d

MODEL = os.environ["AAM25D_FIT_MODEL"]
TOOLS = os.environ["AAM25D_TOOLS_DIR"]
DATA = os.environ.get("AAM25D_DATA") or os.environ.get("AAM25D_DEFAULT_SHARED_DATA", "")
CAPTURES = os.path.join(os.path.dirname(MODEL), "cap", "faces", "cam1")


def read_pts(path):
    text = open(path).read()
    body = text[text.index("{") + 1:text.index("}")].split()
    return np.array(body, dtype=float).reshape(-1, 2) - 1.0  # .pts is 1-based


def read_image(path):
    """An 8-bit PNG as OpenCV reads it: uint8, BGR."""
    import matplotlib.image  # noqa: PLC0415
    rgb = matplotlib.image.imread(path)[:, :, :3]  # float32, value / 255
    return np.ascontiguousarray(np.round(rgb[:, :, ::-1] * 255).astype(np.uint8))


def capture(k):
    return os.path.join(CAPTURES, "face_%03d.png" % k)


@pytest.fixture(scope="module")
def model():
    return aam25d.load_model(MODEL)


def test_model_views_are_read_only_and_inspect_matches_the_tool(model):
    v = model.landmark_count
    assert model.mean_shape.shape == (v, 3)
    assert model.shape_modes.shape[0] == 3 * v
    assert not model.mean_shape.flags.writeable
    with pytest.raises(ValueError):
        model.mean_shape[0, 0] = 1.0
    assert model.camera_matrix.shape == (3, 3)
    R, t = model.base_pose
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-9)
    tool = subprocess.run([os.path.join(TOOLS, "aam25d-inspect"), "--json", MODEL],
                          capture_output=True, text=True, check=True)
    assert model.inspect() == json.loads(tool.stdout)
    assert model.levels == len(model.inspect()["levels"])


def test_fit_from_landmarks_is_the_tools_fit(model, tmp_path):
    """The same image, start and options through Python and through aam25d-fit: the same
    landmarks to 1e-9 px."""
    image_path = str(tmp_path / "face.png")
    shutil.copy(capture(2), image_path)
    shutil.copy(capture(2).replace(".png", ".pts"), str(tmp_path / "face.pts"))
    start = read_pts(capture(2).replace(".png", ".pts"))
    image = read_image(capture(2))
    r = aam25d.Fitter(model).fit(image, start=start)
    assert r.status in ("converged", "iteration_limit")
    out = tmp_path / "out"
    subprocess.run([os.path.join(TOOLS, "aam25d-fit"), "--model", MODEL, "--init", "landmarks",
                    image_path, "-o", str(out)], check=True, capture_output=True)
    tool = json.load(open(str(out / "face.json")))
    assert np.abs(r.landmarks - np.array(tool["landmarks"])).max() < 1e-9
    assert r.iterations == tool["iterations"]
    assert r.shape_camera_mm.shape == (model.landmark_count, 3)
    assert abs(r.yaw - tool["pose"]["yaw_deg"]) < 1e-9
    # A pose start: the fit's own pose, one more fit from there.
    again = aam25d.Fitter(model).fit(image, start=r.pose)
    assert np.abs(again.landmarks - r.landmarks).max() < 2.0
    # The other noise model (one variance, the paper's; per-sample is the default) through both,
    # the same again.
    one_variance = aam25d.Fitter(model, pixel_noise="uniform").fit(image, start=start)
    out_one_variance = tmp_path / "out-one-variance"
    subprocess.run([os.path.join(TOOLS, "aam25d-fit"), "--model", MODEL, "--init", "landmarks",
                    "--pixel-noise", "uniform", image_path, "-o", str(out_one_variance)],
                   check=True, capture_output=True)
    tool_one_variance = json.load(open(str(out_one_variance / "face.json")))
    assert np.abs(one_variance.landmarks - np.array(tool_one_variance["landmarks"])).max() < 1e-9
    assert np.abs(one_variance.lam - np.array(tool_one_variance["lambda"])).max() < 1e-6
    with pytest.raises(ValueError, match="pixel noise"):
        aam25d.Fitter(model, pixel_noise="gaussian")


def test_with_camera_of_its_own_camera_fits_the_same(model):
    """Model.with_camera (aam25d-fit --camera): the model's own camera fits the same; a camera
    of another image size fits images of that size; a bad camera is aam25d.Error."""
    image = read_image(capture(2))
    start = read_pts(capture(2).replace(".png", ".pts"))
    width, height = model.image_size
    own = model.with_camera(model.camera_matrix, model.distortion, (width, height))
    a = aam25d.Fitter(model).fit(image, start=start)
    b = aam25d.Fitter(own).fit(image, start=start)
    assert np.array_equal(a.landmarks, b.landmarks)
    half = model.camera_matrix.copy()
    half[:2] *= 0.5
    half[:2, 2] = (model.camera_matrix[:2, 2] + 0.5) * 0.5 - 0.5
    small = model.with_camera(half, model.distortion, (width // 2, height // 2))
    c = aam25d.Fitter(small).fit(np.ascontiguousarray(image[::2, ::2]), start=(start + 0.5) / 2 - 0.5)
    assert c.status != "diverged"
    assert np.abs((c.landmarks + 0.5) * 2 - 0.5 - a.landmarks).mean() < 2.0
    with pytest.raises(aam25d.Error):
        model.with_camera(np.zeros((3, 3)), model.distortion, (width, height))


def test_with_focal_fits_as_aam25d_fit_focal(model, tmp_path):
    """Model.with_focal (aam25d-fit --focal F): the same camera, so the same landmarks as the
    tool's from the same start; refusals for a focal length that is not one."""
    image_path = capture(4)
    start = read_pts(image_path.replace(".png", ".pts"))
    width, height = model.image_size
    r = aam25d.Fitter(model.with_focal(1100.0, (width, height))).fit(read_image(image_path),
                                                                     start=start)
    out = tmp_path / "fits"
    subprocess.run([os.path.join(TOOLS, "aam25d-fit"), "--model", MODEL, "--init", "landmarks",
                    "--focal", "1100", image_path, "-o", str(out), "--quiet"], check=True,
                   capture_output=True)
    tool = json.load(open(out / "face_004.json"))
    assert tool["camera"]["source"] == "focal"
    assert np.array_equal(r.landmarks, np.array(tool["landmarks"]))
    for bad in (0.0, -5.0, float("nan")):
        with pytest.raises(ValueError, match="focal"):
            model.with_focal(bad, (width, height))


def test_a_photograph_of_another_aspect_ratio_fits_as_the_tool_fits_it(model, tmp_path):
    """An image of another size and aspect ratio (a square crop of a capture) is a photograph of
    an unknown camera: Python fits it through the default field of view, as aam25d-fit does, to
    the same landmarks."""
    import matplotlib.image  # noqa: PLC0415
    image = read_image(capture(2))
    start = read_pts(capture(2).replace(".png", ".pts"))
    height, width = image.shape[:2]
    side = min(width, height) - 40
    x0, y0 = (width - side) // 2, (height - side) // 2
    crop = np.ascontiguousarray(image[y0:y0 + side, x0:x0 + side])
    crop_start = start - np.array([x0, y0])
    r = aam25d.Fitter(model).fit(crop, start=crop_start)
    assert r.status in ("converged", "iteration_limit")
    path = str(tmp_path / "crop.png")
    matplotlib.image.imsave(path, crop[:, :, ::-1])
    with open(str(tmp_path / "crop.pts"), "w") as f:
        f.write("version: 1\nn_points: %d\n{\n" % len(crop_start))
        f.writelines("%.9f %.9f\n" % (x + 1, y + 1) for x, y in crop_start)
        f.write("}\n")
    out = tmp_path / "out"
    run = subprocess.run([os.path.join(TOOLS, "aam25d-fit"), "--model", MODEL, "--init",
                          "landmarks", path, "-o", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    tool = json.load(open(str(out / "crop.json")))
    assert tool["camera"]["source"] == "field of view"
    assert np.abs(r.landmarks - np.array(tool["landmarks"])).max() < 1e-6


def test_thread_pool_gives_the_loops_results(model):
    """One Fitter, fits on two threads (the GIL released): the results of a loop, bit for bit.
    The time ratio is printed (a benchmark's business, not asserted)."""
    fitter = aam25d.Fitter(model)
    jobs = [(read_image(capture(k)), read_pts(capture(k).replace(".png", ".pts")) + 3.0)
            for k in range(12)]
    t0 = time.perf_counter()
    loop = [fitter.fit(image, start=start) for image, start in jobs]
    t_loop = time.perf_counter() - t0
    t0 = time.perf_counter()
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        pooled = list(pool.map(lambda job: fitter.fit(job[0], start=job[1]), jobs))
    t_pool = time.perf_counter() - t0
    for a, b in zip(loop, pooled):
        assert a.status == b.status
        assert np.array_equal(a.landmarks, b.landmarks)
    print("12 fits: loop %.3f s, two threads %.3f s, ratio %.2f"
          % (t_loop, t_pool, t_loop / t_pool))


def test_automatic_start_and_tracker(model):
    fitter = aam25d.Fitter(model)
    image = read_image(capture(2))
    r = fitter.fit(image)  # the automatic start: dlib's points on this ibug68 model
    assert r.status != "no_face"
    assert r.init == "dlib"
    blank = np.full_like(image, 128)
    assert fitter.fit(blank).status == "no_face"
    tracker = aam25d.Tracker(fitter)
    first = tracker.track(image)  # a video's first frame starts from dlib's points too
    assert first.init == "dlib" and not first.redetected and first.status != "no_face"
    assert np.abs(first.landmarks - r.landmarks).max() < 2.0
    second = tracker.track(image)
    assert not second.redetected and second.init == "tracked"
    assert not first.shape_refit and not second.shape_refit  # a plausible face either way
    assert np.abs(second.landmarks - first.landmarks).max() < 2.0


def test_detection_start_tries_the_near_misses_as_the_tool_does(model, tmp_path):
    """Capture 10's face is turned so far that dlib's detector rejects it (a near miss), with
    background patches nearly taken too: Python's detection start chooses among them as
    aam25d-fit --init detector does, to the same landmarks and box."""
    image_path = str(tmp_path / "face.png")
    shutil.copy(capture(10), image_path)
    r = aam25d.Fitter(model, init="detector").fit(read_image(capture(10)))
    assert r.status != "no_face" and r.init == "detector"
    out = tmp_path / "out"
    subprocess.run([os.path.join(TOOLS, "aam25d-fit"), "--model", MODEL, "--init", "detector",
                    image_path, "-o", str(out)], check=True, capture_output=True)
    tool = json.load(open(str(out / "face.json")))
    assert tool["starts_tried"] >= 2
    assert np.abs(r.landmarks - np.array(tool["landmarks"])).max() < 1e-9
    box = tool["detection_box"]
    assert tuple(r.detection_box) == (box["x"], box["y"], box["width"], box["height"])


@pytest.fixture(scope="module")
def imm_model(tmp_path_factory):
    """A model of IMM persons 01-05 by aam25d-build's defaults (a few seconds)."""
    imm = os.path.join(DATA, "imm")
    if not os.path.isdir(imm):
        pytest.skip("no IMM data at " + imm)
    d = tmp_path_factory.mktemp("imm")
    persons = d / "persons"
    persons.mkdir()
    for name in os.listdir(imm):
        if name[:2] in ("01", "02", "03", "04", "05"):
            shutil.copy(os.path.join(imm, name), str(persons / name))
    path = str(d / "imm.aam25d")
    subprocess.run([os.path.join(TOOLS, "aam25d-build"), "--multiview", str(persons), "--views",
                    "1,3,4,5", "-o", path], check=True, capture_output=True)
    return path


def test_default_fit_is_the_command_lines_on_imm(imm_model, tmp_path):
    """aam25d.Fitter(model).fit(image) and aam25d-fit, both with their defaults, on IMM images
    the model saw (05-2m: 1.00 px apart while Python started from detector boxes alone) and
    persons it did not: the same start policy (fitter/automatic_start.h), the same landmarks."""
    imm = os.path.join(DATA, "imm")
    names = ["05-2m.jpg", "02-4m.jpg", "12-1f.jpg", "16-3m.jpg", "29-6m.jpg", "30-1f.jpg"]
    inputs = tmp_path / "in"
    inputs.mkdir()
    for n in names:
        shutil.copy(os.path.join(imm, n), str(inputs / n))
    out = tmp_path / "out"
    subprocess.run([os.path.join(TOOLS, "aam25d-fit"), "--model", imm_model, str(inputs), "-o",
                    str(out)], check=True, capture_output=True)
    fitter = aam25d.Fitter(aam25d.load_model(imm_model))
    for n in names:
        r = fitter.fit(aam25d.read_image(str(inputs / n)))
        tool = json.load(open(str(out / n.replace(".jpg", ".json"))))
        assert r.status == tool["status"], n
        assert r.init == tool["init"], n
        assert np.abs(r.landmarks - np.array(tool["landmarks"])).max() < 1e-6, n
        assert r.iterations == tool["iterations"], n
    with pytest.raises(aam25d.Error, match="missing.jpg"):
        aam25d.read_image(str(tmp_path / "missing.jpg"))


def test_tracker_restored_from_a_stored_frame_goes_on_as_the_original(model):
    """A stopped run resumed: a new Tracker restored from what was kept of frame 1 (its arrays,
    as a caller would store them) fits frame 2 exactly as the tracker that ran on."""
    fitter = aam25d.Fitter(model)
    frames = [read_image(capture(k)) for k in (2, 2, 3)]
    tracker = aam25d.Tracker(fitter)
    results = [tracker.track(f) for f in frames]
    assert all(r.status != "no_face" for r in results)
    stored = {k: np.array(getattr(results[1], k)).tolist() for k in ("R", "t", "p", "lam")}
    resumed = aam25d.Tracker(fitter)
    resumed.restore(json.loads(json.dumps(stored)))
    again = resumed.track(frames[2])
    assert not again.redetected
    assert np.abs(again.landmarks - results[2].landmarks).max() <= 1e-9
    resumed.restore(results[1])  # the FitResult itself
    assert np.abs(resumed.track(frames[2]).landmarks - results[2].landmarks).max() <= 1e-9
    resumed.restore(None)  # lost: the next frame is re-detected
    assert resumed.track(frames[2]).redetected
    with pytest.raises(ValueError, match="restore's p"):
        resumed.restore(dict(stored, p=[0.0]))


def test_sliding_contour_is_the_tools(tmp_path):
    """A model built with --contour-slide on, fitted through Python and aam25d-fit, with the
    slide (the default, contour_slide='model') and without it ('off'): the same landmarks."""
    sliding_model = str(tmp_path / "sliding.aam25d")
    cap = os.path.dirname(CAPTURES)
    subprocess.run([os.path.join(TOOLS, "aam25d-build"), "--stereo", CAPTURES,
                    os.path.join(cap, "cam2"), "--calib",
                    os.path.join(os.path.dirname(cap), "rig_truth.yml"), "--contour-slide", "on",
                    "--prior", "1000", "-o", sliding_model], check=True, capture_output=True)
    m = aam25d.load_model(sliding_model)
    assert len(m.inspect()["sliding_contour_vertices"]) >= 10
    k = 7
    image_path = str(tmp_path / "face.png")
    shutil.copy(capture(k), image_path)
    shutil.copy(capture(k).replace(".png", ".pts"), str(tmp_path / "face.pts"))
    start = read_pts(capture(k).replace(".png", ".pts"))
    image = read_image(capture(k))
    fits = {}
    for mode in ("model", "off"):
        r = aam25d.Fitter(m, contour_slide=mode).fit(image, start=start)
        out = tmp_path / ("out-" + mode)
        subprocess.run([os.path.join(TOOLS, "aam25d-fit"), "--model", sliding_model, "--init",
                        "landmarks", "--contour-slide", mode, image_path, "-o", str(out)],
                       check=True, capture_output=True)
        tool = json.load(open(str(out / "face.json")))
        assert np.abs(r.landmarks - np.array(tool["landmarks"])).max() < 1e-9, mode
        fits[mode] = r.landmarks
    # The slide moves the turned face's contour points, not every point alike.
    assert np.abs(fits["model"] - fits["off"]).max() > 1e-6
    with pytest.raises(ValueError, match="contour_slide must be"):
        aam25d.Fitter(m, contour_slide="on")


def test_2d3d_fields_are_the_tools(tmp_path):
    """A 2D+3D AAM (aam25d-build --2d --nrsfm) fitted by SIC 2D+3D through Python and
    aam25d-fit: the same landmarks, 3D shape parameters, weak-perspective scale and
    similarity."""
    model_path = str(tmp_path / "2d3d.aam25d")
    subprocess.run([os.path.join(TOOLS, "aam25d-build"), "--2d", CAPTURES, "--nrsfm",
                    "-o", model_path], check=True, capture_output=True)
    m = aam25d.load_model(model_path)
    k = 4
    image_path = str(tmp_path / "face.png")
    shutil.copy(capture(k), image_path)
    shutil.copy(capture(k).replace(".png", ".pts"), str(tmp_path / "face.pts"))
    start = read_pts(capture(k).replace(".png", ".pts"))
    r = aam25d.Fitter(m, algorithm="sic2d3d").fit(read_image(capture(k)), start=start)
    out = tmp_path / "out"
    subprocess.run([os.path.join(TOOLS, "aam25d-fit"), "--model", model_path, "--algorithm",
                    "sic2d3d", "--init", "landmarks", image_path, "-o", str(out)],
                   check=True, capture_output=True)
    tool = json.load(open(str(out / "face.json")))
    assert np.abs(r.landmarks - np.array(tool["landmarks"])).max() < 1e-9
    assert r.p3d.size == len(tool["shape3d"]["p"]) > 0
    assert np.abs(r.p3d - np.array(tool["shape3d"]["p"])).max() < 1e-9
    assert r.weak_perspective_scale == pytest.approx(tool["shape3d"]["scale"], rel=1e-12)
    assert r.weak_perspective_scale > 0
    assert np.abs(r.similarity - np.array(tool["similarity"]["q"])).max() < 1e-9
    assert r.visible_fraction == 1.0
    # A 2.5D fit has none of them.
    plain = aam25d.Fitter(aam25d.load_model(MODEL)).fit(read_image(capture(k)), start=start)
    assert plain.p3d.size == 0 and plain.weak_perspective_scale == 0


def test_bad_arrays_and_files_are_refused(model, tmp_path):
    fitter = aam25d.Fitter(model)
    image = read_image(capture(2))
    start = read_pts(capture(2).replace(".png", ".pts"))
    with pytest.raises(TypeError):
        fitter.fit(image.astype(np.int64), start=start)
    with pytest.raises(TypeError):
        fitter.fit("face.png", start=start)
    with pytest.raises(ValueError):
        fitter.fit(image[:, :, :2].copy(), start=start)
    with pytest.raises(ValueError):
        fitter.fit(image[:, ::2], start=start)  # not C-contiguous
    with pytest.raises(ValueError):
        fitter.fit(image, start=start[:10])
    with pytest.raises(ValueError):
        fitter.fit(image, start=(np.eye(3), np.zeros(2)))
    # Another image size is a photograph of an unknown camera, not an error (the test above).
    assert fitter.fit(image[:100, :100].copy(), start=start).status in (
        "converged", "iteration_limit", "diverged")
    with pytest.raises(ValueError):
        aam25d.Fitter(model, algorithm="magic")
    with pytest.raises(ValueError):
        aam25d.Fitter(model, prior=-1)
    with pytest.raises(ValueError, match="init must be"):
        aam25d.Fitter(model, init="landmarks")
    with pytest.raises(ValueError, match="detector must be"):
        aam25d.Fitter(model, detector="mtcnn")
    corrupt = tmp_path / "corrupt.aam25d"
    corrupt.write_bytes(open(MODEL, "rb").read()[:1000])
    with pytest.raises(aam25d.Error, match="corrupt.aam25d"):
        aam25d.load_model(str(corrupt))
