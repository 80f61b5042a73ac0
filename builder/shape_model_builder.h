#pragma once
// Metric 3D shapes (camera-1 frame) -> GPA -> PDM frame and base pose -> PCA -> projected base
// mesh, and the contour landmarks' curves (common/contour_slide.h): the shape half of a model
// file.
#include <string>
#include <vector>

#include "builder/gpa.h"
#include "builder/shape_pca.h"
#include "common/model.h"

namespace aam25d {

struct ShapeModelBuild {
  Model model;  // no appearance yet
  GpaResult gpa;
  std::vector<Points3> aligned;                // training shapes in the PDM frame
  std::vector<RigidTransform> training_poses;  // PDM frame -> camera 1, per shape
  double total_variance = 0;
};

// `contour_slide`: give the contour landmarks curves (aam25d-build --contour-slide on).
ShapeModelBuild buildShapeModel(const std::vector<Points3>& shapes, const Camera& camera,
                                const std::string& landmark_scheme,
                                const ShapePcaOptions& options = {}, bool contour_slide = false);

// Current UTC time as ISO 8601 (for the model's creation stamp).
std::string utcTimestamp();

}  // namespace aam25d
