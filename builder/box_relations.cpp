#include "builder/box_relations.h"

#include "common/image_file.h"
#include "fitter/automatic_start.h"
#include "fitter/initial_estimate.h"

namespace aam25d {

std::vector<std::unique_ptr<FaceDetector>> buildTimeFaceDetectors() {
  std::vector<std::unique_ptr<FaceDetector>> detectors;
  for (const char* name : kFaceDetectorNames)
    if (isFaceDetectorBuilt(name)) detectors.push_back(makeFaceDetector(name));
  return detectors;
}

std::map<std::string, int> addDetectorBoxRelations(Model& model,
                                                   const std::vector<TextureSample>& samples,
                                                   int max_detections) {
  const std::vector<std::unique_ptr<FaceDetector>> detectors = buildTimeFaceDetectors();
  std::vector<std::vector<BoxRelation>> relations(detectors.size());
  // The model's own camera's images and the photographs (--photos): where a detector meets
  // faces as aam25d-fit hands them over (a rig's other views show the same faces again).
  std::vector<int> candidates;
  for (size_t i = 0; i < samples.size(); ++i)
    if (samples[i].view == 0 || samples[i].view == kPhotographView)
      candidates.push_back(static_cast<int>(i));
  for (int i : evenlySpread(candidates, max_detections)) {
    const TextureSample& s = samples[i];
    // In colour, as aam25d-fit hands its images to the detector.
    const cv::Mat image = readImageFile(s.image, ImageMode::kColour);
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
