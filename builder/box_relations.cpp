#include "builder/box_relations.h"

#include <opencv2/imgcodecs.hpp>

#include "builder/training_fits.h"
#include "fitter/haar_face_detector.h"
#include "fitter/initial_estimate.h"
#ifdef AAM25D_WITH_DLIB
#include "datasets/dlib_face_detector.h"
#endif

namespace aam25d {

std::vector<std::unique_ptr<FaceDetector>> buildTimeFaceDetectors() {
  std::vector<std::unique_ptr<FaceDetector>> detectors;
  detectors.push_back(std::make_unique<HaarFaceDetector>());
#ifdef AAM25D_WITH_DLIB
  detectors.push_back(std::make_unique<DlibFaceDetector>());
#endif
  return detectors;
}

std::map<std::string, int> addDetectorBoxRelations(Model& model,
                                                   const std::vector<TextureSample>& samples,
                                                   int max_detections) {
  const std::vector<std::unique_ptr<FaceDetector>> detectors = buildTimeFaceDetectors();
  std::vector<std::vector<BoxRelation>> relations(detectors.size());
  for (int i : evenlySpread(ownCameraSamples(samples), max_detections)) {
    const TextureSample& s = samples[i];
    // In colour, as aam25d-fit hands its images to the detector.
    const cv::Mat image = cv::imread(s.image, cv::IMREAD_COLOR);
    if (image.empty()) continue;
    for (size_t d = 0; d < detectors.size(); ++d)
      if (const auto r = boxRelationInImage(*detectors[d], image, s.vertices))
        relations[d].push_back(*r);
  }
  std::map<std::string, int> detections;
  for (size_t d = 0; d < detectors.size(); ++d) {
    const std::string name = detectors[d]->name();
    detections[name] = static_cast<int>(relations[d].size());
    if (const auto median = medianBoxRelation(relations[d]))
      model.box_relations[name] = Eigen::Vector3d(median->dx, median->dy, median->width);
  }
  return detections;
}

}  // namespace aam25d
