// aam25d-landmark: writes landmarks (.pts) for every image of one or more folders, the bootstrap
// annotation the builder needs for camera images that come without landmarks: dlib's 68 points,
// or a fitted model (a 2D AAM, as the paper annotated its stereo pairs).
//
// Exit status: 0 when at least one image has landmarks (written now or kept), 1 on bad input
// (missing folder, no images, unreadable predictor, clashing outputs) or when no face was found
// anywhere, 2 on a usage error.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "builder/landmark_source.h"
#include "common/cli.h"
#include "common/error.h"
#include "common/model_file.h"
#include "datasets/image_folder.h"
#include "datasets/landmark_io.h"
#include "fitter/dlib_landmark_source.h"

namespace fs = std::filesystem;

namespace {

void printUsage(std::ostream& out) {
  out << "usage: aam25d-landmark DIR... [-o OUTDIR] [--predictor PATH | --model MODEL] "
         "[--overwrite]\n"
         "  Finds the largest face in every image of each DIR with dlib and writes its 68\n"
         "  iBUG landmarks as <stem>.pts beside the image, or in OUTDIR/<folder name>/.\n"
         "  -o OUTDIR          write under OUTDIR/<folder name>/ instead of beside the images\n"
         "  --predictor PATH   dlib shape predictor (default "
      << aam25d::kDefaultDlibPredictorPath
      << ")\n"
         "  --model MODEL      fit this model instead of dlib (Viola-Jones start): a 2D AAM\n"
         "                     (aam25d-build --2d; SIC) or a 2.5D model (ESFA); its scheme\n"
         "  --algorithm NAME   the fitting algorithm with --model (sic2d, po2d, esfa, ...)\n"
         "  --max-iterations N iterations per fit with --model (default 60)\n"
         "  --overwrite        replace existing .pts files (default: keep them)\n"
         "Exit: 0 if any image has landmarks, 1 on bad input or no face at all, 2 on usage.\n";
}

struct Options {
  std::vector<std::string> dirs;
  std::string out_dir;
  std::string predictor = aam25d::kDefaultDlibPredictorPath;
  std::string model, algorithm;
  int max_iterations = 60;
  bool predictor_given = false;
  bool overwrite = false;
};

// Returns false (after printing why) on a usage error.
bool parseArgs(int argc, char** argv, Options* opt, bool* help) {
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](std::string* dst) {
      if (i + 1 >= argc) {
        std::cerr << "aam25d-landmark: " << a << " needs a value\n";
        return false;
      }
      *dst = argv[++i];
      return true;
    };
    if (a == "-h" || a == "--help") {
      *help = true;
      return true;
    } else if (a == "-o" || a == "--output") {
      if (!value(&opt->out_dir)) return false;
    } else if (a == "--predictor") {
      if (!value(&opt->predictor)) return false;
      opt->predictor_given = true;
    } else if (a == "--model") {
      if (!value(&opt->model)) return false;
    } else if (a == "--algorithm") {
      if (!value(&opt->algorithm)) return false;
    } else if (a == "--max-iterations") {
      std::string n;
      if (!value(&n)) return false;
      try {
        size_t used = 0;
        opt->max_iterations = std::stoi(n, &used);
        if (used != n.size() || opt->max_iterations < 1) throw std::invalid_argument(n);
      } catch (const std::exception&) {
        std::cerr << "aam25d-landmark: --max-iterations needs a positive integer\n";
        return false;
      }
    } else if (a == "--overwrite") {
      opt->overwrite = true;
    } else if (a.size() > 1 && a[0] == '-') {
      std::cerr << "aam25d-landmark: unknown option '" << a << "'\n";
      return false;
    } else {
      opt->dirs.push_back(a);
    }
  }
  if (opt->dirs.empty()) {
    std::cerr << "aam25d-landmark: no image folder given\n";
    return false;
  }
  if (!opt->model.empty() && opt->predictor_given) {
    std::cerr << "aam25d-landmark: give --predictor or --model, not both\n";
    return false;
  }
  if (opt->model.empty() && !opt->algorithm.empty()) {
    std::cerr << "aam25d-landmark: --algorithm needs --model\n";
    return false;
  }
  return true;
}

// The folder's own name, also for "dir/" and "." arguments.
std::string folderName(const std::string& dir) {
  fs::path p = fs::path(dir).lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  std::string name = p.filename().string();
  if (name.empty() || name == "." || name == "..") {
    std::error_code ec;
    name = fs::weakly_canonical(dir, ec).filename().string();
  }
  return name;
}

struct Job {
  std::string image;
  std::string pts;
  size_t folder;
};

struct FolderReport {
  std::string dir;
  size_t images = 0, written = 0, kept = 0;
  std::vector<std::string> no_face, unreadable;
};

int run(const Options& opt) {
  // Everything that can be checked is checked before the first file is written.
  std::vector<FolderReport> folders;
  std::vector<Job> jobs;
  std::map<std::string, std::string> output_owner;  // .pts path -> image, to catch clashes
  for (const std::string& dir : opt.dirs) {
    std::vector<std::string> images = aam25d::listImages(dir);
    FolderReport report;
    report.dir = dir;
    report.images = images.size();
    fs::path target_dir =
        opt.out_dir.empty() ? fs::path(dir) : fs::path(opt.out_dir) / folderName(dir);
    for (const std::string& image : images) {
      std::string pts = (target_dir / (fs::path(image).stem().string() + ".pts")).string();
      auto [it, inserted] = output_owner.emplace(pts, image);
      if (!inserted) {
        throw aam25d::Error(pts, "would be written for both '" + it->second + "' and '" + image +
                                     "'; give folders with distinct image names or no -o");
      }
      jobs.push_back({image, pts, folders.size()});
    }
    folders.push_back(report);
  }

  std::unique_ptr<aam25d::LandmarkSource> source_owner;
  if (opt.model.empty()) {
    std::cerr << "loading " << opt.predictor << "\n";
    source_owner = std::make_unique<aam25d::DlibLandmarkSource>(opt.predictor);
  } else {
    std::cerr << "loading " << opt.model << "\n";
    try {
      source_owner = std::make_unique<aam25d::AamLandmarkSource>(aam25d::loadModel(opt.model),
                                                                 opt.algorithm, opt.max_iterations);
    } catch (const aam25d::Error& e) {
      if (std::string(e.what()).find(opt.model) != std::string::npos) throw;  // named already
      throw aam25d::Error(opt.model, e.what());
    }
  }
  aam25d::LandmarkSource& source = *source_owner;

  std::error_code ec;
  double detect_seconds = 0;
  size_t detected_images = 0;
  for (size_t j = 0; j < jobs.size(); ++j) {
    const Job& job = jobs[j];
    FolderReport& report = folders[job.folder];
    const std::string tag =
        "[" + std::to_string(j + 1) + "/" + std::to_string(jobs.size()) + "] " + job.image + ": ";
    if (!opt.overwrite && fs::exists(job.pts, ec)) {
      ++report.kept;
      std::cerr << tag << "kept existing " << job.pts << "\n";
      continue;
    }
    cv::Mat image = cv::imread(job.image, cv::IMREAD_COLOR);
    if (image.empty()) {
      report.unreadable.push_back(fs::path(job.image).filename().string());
      std::cerr << tag << "cannot read the image\n";
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    std::optional<aam25d::Landmarks2D> landmarks = source.detect(image);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    detect_seconds += seconds;
    ++detected_images;
    char timing[32];
    std::snprintf(timing, sizeof(timing), " (%.3f s)", seconds);
    if (!landmarks) {
      report.no_face.push_back(fs::path(job.image).filename().string());
      std::cerr << tag << "no face found" << timing << "\n";
      continue;
    }
    fs::path parent = fs::path(job.pts).parent_path();
    if (!parent.empty()) {
      fs::create_directories(parent, ec);
      if (ec) throw aam25d::Error(parent.string(), "cannot create folder: " + ec.message());
    }
    aam25d::writePts(job.pts, *landmarks);
    ++report.written;
    std::cerr << tag << landmarks->size() << " points -> " << job.pts << timing << "\n";
  }

  size_t images = 0, written = 0, kept = 0, no_face = 0, unreadable = 0;
  for (const FolderReport& r : folders) {
    std::cout << r.dir << ": " << r.images << " images, " << r.written << " landmarked";
    if (r.kept) std::cout << ", " << r.kept << " kept (existing .pts)";
    std::cout << ", " << r.no_face.size() << " without a face";
    if (!r.unreadable.empty()) std::cout << ", " << r.unreadable.size() << " unreadable";
    std::cout << "\n";
    for (const std::string& n : r.no_face) std::cout << "  no face: " << n << "\n";
    for (const std::string& n : r.unreadable) std::cout << "  unreadable: " << n << "\n";
    images += r.images;
    written += r.written;
    kept += r.kept;
    no_face += r.no_face.size();
    unreadable += r.unreadable.size();
  }
  std::cout << "total: " << images << " images in " << folders.size() << " folders, " << written
            << " landmarked, " << kept << " kept, " << no_face << " without a face, " << unreadable
            << " unreadable";
  if (detected_images) {
    char mean[48];
    std::snprintf(mean, sizeof(mean), "; %.3f s per image", detect_seconds / detected_images);
    std::cout << mean;
  }
  std::cout << "\n";
  if (written + kept == 0) {
    std::cerr << "aam25d-landmark: no face found in any image\n";
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  aam25d::exitOnVersionFlag("aam25d-landmark", argc, argv);
  aam25d::prepareToolProcess();  // write errors reported, temporaries removed on SIGINT
  Options opt;
  bool help = false;
  if (!parseArgs(argc, argv, &opt, &help)) {
    printUsage(std::cerr);
    return 2;
  }
  if (help) {
    printUsage(std::cout);
    return 0;
  }
  try {
    return run(opt);
  } catch (const std::exception& e) {
    std::cerr << "aam25d-landmark: " << e.what() << "\n";
    return 1;
  }
}
