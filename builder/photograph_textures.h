#pragma once
// Training textures from annotated photographs of unknown cameras (aam25d-build --photos): the
// 3D PDM is fitted to each photograph's landmarks with its focal length unknown
// (builder/photo_fit.h), and the fitted mesh's projection through that camera warps the
// photograph into the texture frame. Only the appearance learns from them: the PDM comes from
// the lab source (--multiview, --stereo), and the fits of the model's own camera (prior
// selection, robust scales) keep to that source's images.
#include <string>
#include <vector>

#include "builder/photo_fit.h"
#include "builder/training_textures.h"
#include "common/model.h"

namespace aam25d {

struct PhotographFit {
  std::string image;
  Landmarks2D landmarks;  // as read from their file (landmarks.source)
  PhotoFit fit;
};

struct PhotographReport {
  int listed = 0;                     // images in the folders
  std::vector<std::string> left_out;  // one line per photograph left out, naming it and why
};

// Fits every photograph in `images` (its landmark file beside it, same stem), in parallel. A
// photograph without a landmark file, whose file does not decode or read, whose landmark count
// is not the model's, or whose fit is implausible (implausiblePhotoFit) is left out and named in
// the report. Throws Error naming `folders` when none is left.
std::vector<PhotographFit> fitPhotographs(const Model& model,
                                          const std::vector<std::string>& images,
                                          const std::string& folders,
                                          const PhotoFitOptions& options, PhotographReport* report);

// The same photographs fitted again by another PDM of the same landmarks (the one their lifted
// shapes joined); a fit now implausible is left out and named in the report.
std::vector<PhotographFit> refitPhotographs(const Model& model,
                                            const std::vector<PhotographFit>& fits,
                                            const PhotoFitOptions& options,
                                            PhotographReport* report);

// The photographs' meshes (view kPhotographView, group -1).
std::vector<TextureSample> photographTextureSamples(const Model& model,
                                                    const std::vector<PhotographFit>& fits);

}  // namespace aam25d
