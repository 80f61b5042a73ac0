#pragma once
// aam25d-fit's counts over a run (images, a video's frames, a rig's frames): how many fits
// converged, stopped at the limit, diverged or found no face, their mean iterations and time;
// and the --verbose line of one record.
#include <nlohmann/json.hpp>

#include "fitter/tools/fit_output.h"

namespace aam25d {

struct Summary {
  int inputs = 0, fits = 0, converged = 0, iteration_limit = 0, diverged = 0, no_face = 0;
  int redetections = 0, videos = 0;
  int shape_refits = 0;  // video frames fitted again for an implausible shape
  double iterations = 0, time_ms = 0;

  void add(const FitRecord& r);
  // Another run's counts (a video's, a rig's), every field summed.
  void add(const Summary& other);
  // A finished video's summary as json() wrote it (a video --resume leaves as it is).
  void addJson(const nlohmann::json& j);
  int records() const { return fits + no_face; }
  // {"frames", "converged", "iteration_limit", "diverged", "no_face", "redetections",
  // "shape_refits", "mean_iterations", "mean_time_ms"}: a video's "summary".
  nlohmann::json json() const;
};

// --verbose: one line per image or frame (status, iterations per level, error, start, time).
void printRecordLine(const FitRecord& r);

}  // namespace aam25d
