#pragma once
// Rig calibration files in OpenCV FileStorage YAML, so OpenCV users can read ours and we can read
// theirs. Per camera i (1-based): K<i> (3x3), D<i> (1xN), R<i>, T<i> (camera 1 -> camera i, T in
// mm), image_size<i>; plus num_cameras, image_size (camera 1), rms, camera_rms, rms<i>.
#include <string>

#include "common/camera.h"
#include "common/rig.h"

namespace aam25d {

// Writes atomically (temporary file renamed into place), always as YAML; gzipped when `path`
// ends in .gz, as OpenCV does.
void writeRig(const std::string& path, const Rig& rig);

// Reads a rig written by writeRig (or by hand, same keys). R1/T1 may be absent (identity); R<i>
// and T<i> are required for every other camera. Throws Error naming the file and the problem
// (missing file, unparsable, missing key, wrong shape, non-finite values, invalid K or R).
Rig readRig(const std::string& path);

// One camera's intrinsics (1-based index) from K<i> or M<i> (OpenCV's sample intrinsics.yml) and
// D<i>; width/height come from image_size<i> or image_size when present, else stay 0.
Camera readCameraIntrinsics(const std::string& path, int index);

}  // namespace aam25d
