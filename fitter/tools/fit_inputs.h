#pragma once
// aam25d-fit's inputs: image files, folders of images, videos, stream URLs and capture devices,
// each classified up front (or refused) with the output name it writes under.
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "common/landmarks.h"
#include "common/model.h"
#include "fitter/types.h"

namespace aam25d {

struct Input {
  std::string path;  // a file, a stream URL, a device file, or "device:N" (--input-device)
  bool video = false;
  // A live source (a stream URL, a device): frames as they come, no frame count, no resume.
  bool stream = false;
  int device = -1;        // --input-device N
  std::string stem;       // output name stem
  Landmarks2D landmarks;  // --init landmarks: the start (read before anything is written)
};

// Folders expand to their images (not their subfolders); every file is classified as an image
// or a video, or refused (an Error naming it). `devices`: --input-device indices.
std::vector<Input> expandInputs(const std::vector<std::string>& args,
                                const std::vector<int>& devices);

// Refuses two inputs with the same output stem, and an output folder whose outputs would
// replace an input's own landmark file.
void checkOutputNames(const std::vector<Input>& inputs, const std::string& out_dir);

// Opens a video input (a file, a stream URL, a device file or a device index) without the
// video back ends' complaints on stderr; false when it cannot.
bool openCapture(const Input& in, cv::VideoCapture* cap);

// --init landmarks: every input's landmark file, read up front so that a missing or wrong one
// stops the run before anything is written.
void readStartLandmarks(std::vector<Input>& inputs, int vertex_count);

// The start from an input's landmarks (an Error naming its landmark file when they cannot
// start the model).
InitialEstimate landmarkStart(const Model& model, const Input& in);

}  // namespace aam25d
