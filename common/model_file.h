#pragma once
// Reading and writing the versioned model file (docs/model-format.md).
#include <string>

#include "common/model.h"

namespace aam25d {

inline constexpr char kModelMagic[] = "AAM25DMF";
inline constexpr uint16_t kModelFormatMajor = 1;
// 1.1: base mesh + appearance; 1.2: robust scale, detector box; 1.3: 2D AAM models (pdm2d.*);
// 1.4: the MAP fit's default prior weight; 1.5: coarse-to-fine levels (coarse<i>.*); 1.6: dlib
// detector box relation; 1.7: the appearance's feature type (meta "features"), channel-major
// appearance vectors of channels x pixels; 1.8: a 2D model's 3D shape (shape3d.*); 1.9: the
// texture frame's outline band (base_mesh.band); 1.10: the dlib anchors' default deviation
// (fit.anchor_sd); 1.11: the contour landmarks' curves across the cheeks (pdm.contour)
inline constexpr uint16_t kModelFormatMinor = 11;

// Writes atomically (temporary file + rename). Throws aam25d::Error naming the path.
void saveModel(const Model& model, const std::string& path);

// Refuses, with a message naming the file and the problem: wrong magic, a newer major version,
// a checksum mismatch, truncation, missing records, sizes that disagree, non-finite numbers.
Model loadModel(const std::string& path);

// Throws if the model is not self-consistent (used by both save and load).
void validateModel(const Model& model, const std::string& source);

}  // namespace aam25d
