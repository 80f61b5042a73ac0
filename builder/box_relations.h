#pragma once
// Where the training landmarks sit in each face detector's box (section 5: the mean shape is
// placed with its "scale adjusted to the average AdaBoost detection"): the fitter's detector
// start places s0p with the relation measured for the detector it runs.
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "builder/training_textures.h"
#include "common/face_detector.h"
#include "common/model.h"

namespace aam25d {

// The detectors a build measures: OpenCV's Viola-Jones cascade ("haar") and, in a build with
// dlib, dlib's HOG detector ("dlib").
std::vector<std::unique_ptr<FaceDetector>> buildTimeFaceDetectors();

// Runs the detectors on at most `max_detections` of the samples taken by the model's camera
// (view 0, evenly spread) and sets model.box_relations[detector] to the median relation of the
// detections that contain the landmarks' centre (left unset under 3). Returns, per detector,
// the number of such detections.
std::map<std::string, int> addDetectorBoxRelations(Model& model,
                                                   const std::vector<TextureSample>& samples,
                                                   int max_detections = 60);

}  // namespace aam25d
