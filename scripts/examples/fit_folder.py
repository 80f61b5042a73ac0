#!/usr/bin/env python3
"""Fits every image of a folder with the Python module and plots the landmarks.

    PYTHONPATH=build/python python3 scripts/examples/fit_folder.py MODEL FOLDER [OUT.png]

Starts each fit from a face detection (dlib's HOG detector where aam25d was built with dlib,
else the Viola-Jones cascade), fits on two threads with one Fitter, prints one line per image
and draws the first images with their landmarks into OUT.png (default fits.png).
"""
import concurrent.futures
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import aam25d  # noqa: E402

EXTENSIONS = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff")


def read_bgr(path):
    """uint8 BGR, as cv2.imread gives it (matplotlib reads PNG as floats, JPEG as uint8 RGB)."""
    rgb = matplotlib.image.imread(path)
    if rgb.dtype != np.uint8:
        rgb = np.round(rgb * 255).astype(np.uint8)
    if rgb.ndim == 2:
        return np.ascontiguousarray(rgb)
    return np.ascontiguousarray(rgb[:, :, 2::-1])


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    model = aam25d.load_model(sys.argv[1])
    out = sys.argv[3] if len(sys.argv) > 3 else "fits.png"
    names = sorted(f for f in os.listdir(sys.argv[2]) if f.lower().endswith(EXTENSIONS))
    images = [read_bgr(os.path.join(sys.argv[2], f)) for f in names]
    fitter = aam25d.Fitter(model)
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as pool:
        results = list(pool.map(fitter.fit, images))
    for name, r in zip(names, results):
        print("%s: %s, %d iterations, yaw %.1f deg, distance %.0f mm"
              % (name, r.status, r.iterations, r.yaw, r.t[2] if r.status != "no_face" else 0))
    shown = [(n, im, r) for n, im, r in zip(names, images, results) if r.status != "no_face"][:6]
    if not shown:
        sys.exit("no face found in " + sys.argv[2])
    fig, axes = plt.subplots(1, len(shown), figsize=(4 * len(shown), 4), squeeze=False)
    for ax, (name, image, r) in zip(axes[0], shown):
        ax.imshow(image[:, :, ::-1] if image.ndim == 3 else image, cmap="gray")
        ax.plot(r.landmarks[:, 0], r.landmarks[:, 1], "r.", markersize=3)
        ax.set_title("%s (%s)" % (name, r.status), fontsize=8)
        ax.axis("off")
    fig.savefig(out, dpi=100, bbox_inches="tight")
    print("wrote " + out)


if __name__ == "__main__":
    main()
