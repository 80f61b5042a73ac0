#include "fitter/tools/fit_summary.h"

#include <cstdio>
#include <string>

namespace aam25d {

using Json = nlohmann::json;

void Summary::add(const Summary& other) {
  inputs += other.inputs;
  fits += other.fits;
  converged += other.converged;
  iteration_limit += other.iteration_limit;
  diverged += other.diverged;
  no_face += other.no_face;
  redetections += other.redetections;
  videos += other.videos;
  shape_refits += other.shape_refits;
  iterations += other.iterations;
  time_ms += other.time_ms;
}

void Summary::add(const FitRecord& r) {
  switch (r.fit.status) {
    case FitStatus::kNoFace:
      ++no_face;
      return;
    case FitStatus::kConverged:
      ++converged;
      break;
    case FitStatus::kIterationLimit:
      ++iteration_limit;
      break;
    case FitStatus::kDiverged:
      ++diverged;
      break;
  }
  ++fits;
  iterations += r.fit.iterations;
  time_ms += r.time_ms;
}

void Summary::addJson(const Json& j) {
  const int frames = j.at("frames").get<int>();
  no_face += j.at("no_face").get<int>();
  converged += j.at("converged").get<int>();
  iteration_limit += j.at("iteration_limit").get<int>();
  diverged += j.at("diverged").get<int>();
  redetections += j.at("redetections").get<int>();
  shape_refits += j.value("shape_refits", 0);
  const int fitted = frames - j.at("no_face").get<int>();
  fits += fitted;
  if (fitted > 0) {
    iterations += fitted * j.at("mean_iterations").get<double>();
    time_ms += fitted * j.at("mean_time_ms").get<double>();
  }
}

Json Summary::json() const {
  return {{"frames", records()},
          {"converged", converged},
          {"iteration_limit", iteration_limit},
          {"diverged", diverged},
          {"no_face", no_face},
          {"redetections", redetections},
          {"shape_refits", shape_refits},
          {"mean_iterations", fits ? Json(iterations / fits) : Json()},
          {"mean_time_ms", fits ? Json(time_ms / fits) : Json()}};
}

void printRecordLine(const FitRecord& r) {
  std::string levels;
  for (size_t i = 0; i < r.fit.level_iterations.size(); ++i)
    levels += (i ? "/" : "") + std::to_string(r.fit.level_iterations[i]);
  const std::string where = r.frame >= 0 ? r.image + " frame " + std::to_string(r.frame) : r.image;
  std::printf("%s: %s, %d iterations (%s), error %.2f, start %s, %.1f ms\n", where.c_str(),
              fitStatusName(r.fit.status).c_str(), r.fit.iterations, levels.c_str(), r.fit.error,
              r.init.c_str(), r.time_ms);
}

}  // namespace aam25d
