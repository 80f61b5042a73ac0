#pragma once
// The focal length a photograph's file states (its EXIF data, read with libexif), for fitting a
// photograph of an unknown camera with aam25d-fit (fitter/fitter_cache.h: the stated focal beats
// the default field of view).
#include <optional>
#include <string>

namespace aam25d {

// The focal length in pixels of the image at `path` as decoded, width x height: from its 35 mm
// equivalent focal length (FocalLengthIn35mmFilm, over the 43.27 mm diagonal of a 36 x 24 mm
// frame) where the file has one, else from FocalLength and the focal plane's resolution
// (FocalPlaneXResolution in its FocalPlaneResolutionUnit), scaled to the decoded size by
// PixelXDimension/PixelYDimension where given. nullopt when the file has no EXIF data, none of
// these, or a focal length outside 0.1 to 100 times the image's longer side (not a lens).
std::optional<double> exifFocalPx(const std::string& path, int width, int height);

}  // namespace aam25d
