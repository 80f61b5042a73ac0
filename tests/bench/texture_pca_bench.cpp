// Benchmark of the low-memory texture PCA (builder/texture_pca.h): build time and peak memory for
// N synthetic textures of 70,000 pixels, each N in its own child process so that VmHWM is that
// N's peak; plus, for N = 500, a direct in-memory baseline (full data matrix + BDCSVD, and the
// Gram matrix of the in-memory data) for a speed ratio.
//
//   aam25d-bench-texture-pca            N in {500, 2000, 8000}
//   aam25d-bench-texture-pca --quick    N in {200, 500}
//   aam25d-bench-texture-pca --sizes 500,1000 [--pixels P] [--block B] [--no-baseline]
//                            [--methods gram,randomized]   (default auto; each N with each)
// With both methods, each N both run prints randomized's time as a ratio of gram's and the
// difference in variance explained, beside randomized's measured bound on it.
// Exits non-zero when the largest N's peak memory exceeds 1536 MiB.
#include <unistd.h>

#include <Eigen/Dense>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "builder/texture_pca.h"
#include "common/error.h"
#include "common/thin_svd.h"

namespace aam25d {
namespace {

constexpr double kLimitMib = 1536;

uint64_t splitmix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// Uniform in [-1, 1) from a 64-bit hash.
double uniform(uint64_t key) { return double(splitmix(key) >> 11) * 0x1.0p-52 - 1.0; }

double gaussian(uint64_t key) {
  const double u1 = 0.5 * (uniform(key) + 1.0) + 1e-300, u2 = uniform(key ^ 0x5bd1e995ull);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(M_PI * u2);
}

// Deterministic low-rank + noise textures, generated on every call so that they are never all in
// memory: mean + basis * c_i + noise_i, basis entries in [-1, 1], c_ik ~ N(0, (40 / (k + 1))^2),
// uniform noise in [-3, 3) (about 0.4 % of the variance).
class SyntheticSource : public TextureSource {
 public:
  SyntheticSource(int n, int pixels, int rank = 10) : n_(n), pixels_(pixels), rank_(rank) {
    mean_ = Eigen::VectorXf::NullaryExpr(
        pixels, [](Eigen::Index p) { return float(128 + 60 * uniform(uint64_t(p) * 7 + 1)); });
    basis_ = Eigen::MatrixXf::NullaryExpr(pixels, rank, [pixels](Eigen::Index p, Eigen::Index k) {
      return float(uniform((uint64_t(k) + 1) * 0x100000000ull + uint64_t(p) * 13 + 2));
    });
  }
  int count() const override { return n_; }
  int pixels() const override { return pixels_; }
  void texture(int i, Eigen::VectorXf* out) override {
    Eigen::VectorXf c(rank_);
    for (int k = 0; k < rank_; ++k)
      c[k] = float(40.0 / (k + 1) * gaussian((uint64_t(i) << 20) ^ (uint64_t(k) + 0xabcdef)));
    out->noalias() = basis_ * c;
    *out += mean_;
    // A 32-bit integer hash per pixel: cheap, because pass 2 reads each texture ~N / 512 times.
    const uint32_t base = uint32_t(splitmix(uint64_t(i) + 0x1234567ull));
    float* v = out->data();
    for (int p = 0; p < pixels_; ++p) {
      uint32_t h = base ^ (uint32_t(p) * 0x9E3779B9u);
      h ^= h >> 16;
      h *= 0x7feb352du;
      h ^= h >> 15;
      h *= 0x846ca68bu;
      h ^= h >> 16;
      v[p] += float(int32_t(h)) * (3.0f / 2147483648.0f);
    }
  }

 private:
  int n_, pixels_, rank_;
  Eigen::VectorXf mean_;
  Eigen::MatrixXf basis_;
};

double peakMib() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  return -1;
}

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

std::string topVariances(const Eigen::VectorXd& v) {
  std::ostringstream s;
  s.precision(12);
  for (Eigen::Index k = 0; k < std::min<Eigen::Index>(3, v.size()); ++k)
    s << (k ? "," : "") << v[k];
  return s.str();
}

// Child: one textureModel run; prints a RESULT line for the parent.
int runOne(int n, int pixels, int block, const std::string& method) {
  SyntheticSource source(n, pixels);
  TexturePcaOptions options;
  options.block_size = block;
  options.method = texturePcaMethodFromName(method);
  // Time between callbacks goes to the reporting stage: a callback follows the work it reports.
  std::map<std::string, double> stage_seconds;
  const auto start = std::chrono::steady_clock::now();
  auto last = start;
  std::string current;
  int last_percent = -1;
  options.progress = [&](const std::string& stage, int done, int total) {
    stage_seconds[stage] += seconds(last);
    last = std::chrono::steady_clock::now();
    const int percent = total > 0 ? 100 * done / total : 100;
    if (stage != current || percent / 10 != last_percent / 10) {
      std::fprintf(stderr, "  [N=%d] %s %d%% (%.1f s)\n", n, stage.c_str(), percent,
                   seconds(start));
      current = stage;
      last_percent = percent;
    }
  };
  TexturePcaReport report;
  const AppearanceModel model = textureModel(source, options, &report);
  const double total = seconds(start);
  double sketch_s = 0;
  for (const auto& [stage, t] : stage_seconds)
    if (stage.rfind("randomised", 0) == 0) sketch_s += t;
  std::printf(
      "RESULT n=%d method=%s seconds=%.3f peak_mib=%.1f modes=%d kept=%.7f bound=%.2e "
      "mean_s=%.2f gram_s=%.2f eigen_s=%.2f images_s=%.2f sketch_s=%.2f top=%s\n",
      n, texturePcaMethodName(report.method).c_str(), total, peakMib(), model.modeCount(),
      model.variance_kept, report.unexplained_bound, stage_seconds["texture mean"],
      stage_seconds["texture Gram matrix"], stage_seconds["texture eigen-decomposition"],
      stage_seconds["texture eigen-images"], sketch_s, topVariances(model.variances).c_str());
  return 0;
}

// Child: the direct approach with all textures in memory, "svd" (thin BDCSVD of the centred data
// matrix) or "gram" (X^T X of the in-memory data + SelfAdjointEigenSolver + eigen-images).
int runDirect(const std::string& method, int n, int pixels) {
  SyntheticSource source(n, pixels);
  auto start = std::chrono::steady_clock::now();
  Eigen::MatrixXd x(pixels, n);
  Eigen::VectorXf t;
  for (int i = 0; i < n; ++i) {
    source.texture(i, &t);
    x.col(i) = t.cast<double>();
  }
  const Eigen::VectorXd mean = x.rowwise().mean();
  x.colwise() -= mean;
  Eigen::VectorXd variances;
  if (method == "svd") {
    variances = thinSvd(x).singular_values.array().square() / double(n - 1);
  } else {
    const Eigen::MatrixXd gram = x.transpose() * x;
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(gram);
    const Eigen::VectorXd lambda = eigen.eigenvalues().reverse();
    variances = lambda / double(n - 1);
    const Eigen::MatrixXd modes = x * eigen.eigenvectors().rightCols(10);
    if (!modes.allFinite()) return 1;
  }
  std::printf("RESULT n=%d seconds=%.3f peak_mib=%.1f top=%s\n", n, seconds(start), peakMib(),
              topVariances(variances).c_str());
  return 0;
}

std::map<std::string, std::string> runChild(const std::string& args) {
  char self[4096];
  const ssize_t len = readlink("/proc/self/exe", self, sizeof(self) - 1);
  if (len <= 0) throw Error("cannot find /proc/self/exe");
  self[len] = 0;
  const std::string command = "'" + std::string(self) + "' " + args;
  FILE* pipe = popen(command.c_str(), "r");
  if (!pipe) throw Error("cannot run " + command);
  std::map<std::string, std::string> result;
  char line[4096];
  while (std::fgets(line, sizeof(line), pipe)) {
    std::string s(line);
    if (s.rfind("RESULT ", 0) != 0) {
      std::fputs(line, stdout);
      continue;
    }
    std::istringstream fields(s.substr(7));
    std::string field;
    while (fields >> field) {
      const auto eq = field.find('=');
      if (eq != std::string::npos) result[field.substr(0, eq)] = field.substr(eq + 1);
    }
  }
  const int status = pclose(pipe);
  if (status != 0 || result.empty()) throw Error("child run failed: " + command);
  return result;
}

std::vector<double> parseList(const std::string& s) {
  std::vector<double> v;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) v.push_back(std::stod(item));
  return v;
}

int runAll(const std::vector<int>& sizes, int pixels, int block, bool baseline,
           const std::vector<std::string>& methods) {
  std::printf("texture PCA benchmark: %d pixels, block %d, textures generated on the fly\n", pixels,
              block);
  std::fflush(stdout);
  std::vector<std::map<std::string, std::string>> rows;
  for (int n : sizes)
    for (const std::string& method : methods)
      rows.push_back(runChild("--n " + std::to_string(n) + " --pixels " + std::to_string(pixels) +
                              " --block " + std::to_string(block) + " --method " + method));
  std::printf("\n%7s %10s %10s %10s %8s %8s %8s %8s %8s %6s %10s %9s\n", "N", "method", "build s",
              "peak MiB", "mean s", "gram s", "eigen s", "images s", "sketch s", "modes", "kept",
              "bound");
  for (const auto& r : rows)
    std::printf("%7s %10s %10.2f %10.1f %8.2f %8.2f %8.2f %8.2f %8.2f %6s %10s %9s\n",
                r.at("n").c_str(), r.at("method").c_str(), std::stod(r.at("seconds")),
                std::stod(r.at("peak_mib")), std::stod(r.at("mean_s")), std::stod(r.at("gram_s")),
                std::stod(r.at("eigen_s")), std::stod(r.at("images_s")),
                std::stod(r.at("sketch_s")), r.at("modes").c_str(), r.at("kept").c_str(),
                r.at("bound").c_str());
  // Each N run both ways: randomized against gram, in time and in the variance explained.
  for (const auto& g : rows)
    for (const auto& r : rows)
      if (g.at("n") == r.at("n") && g.at("method") == "gram" && r.at("method") == "randomized")
        std::printf(
            "N=%s: randomized x%.3f gram's time, x%.2f its peak memory; variance explained "
            "%+.2e against gram's (its measured bound %s)\n",
            g.at("n").c_str(), std::stod(r.at("seconds")) / std::stod(g.at("seconds")),
            std::stod(r.at("peak_mib")) / std::stod(g.at("peak_mib")),
            std::stod(r.at("kept")) - std::stod(g.at("kept")), r.at("bound").c_str());

  int baseline_n = 500;
  const std::map<std::string, std::string>* ours = nullptr;
  for (const auto& r : rows)
    if (std::stoi(r.at("n")) == baseline_n) ours = &r;
  if (baseline && ours) {
    std::printf("\nbaseline at N=%d (all textures in memory, double):\n", baseline_n);
    const double t = std::stod(ours->at("seconds"));
    const std::vector<double> ref = parseList(ours->at("top"));
    for (const std::string method : {"svd", "gram"}) {
      const auto r = runChild("--direct " + method + " --n " + std::to_string(baseline_n) +
                              " --pixels " + std::to_string(pixels));
      const std::vector<double> top = parseList(r.at("top"));
      double diff = 0;
      for (size_t k = 0; k < std::min(top.size(), ref.size()); ++k)
        diff = std::max(diff, std::abs(top[k] - ref[k]) / ref[k]);
      std::printf(
          "  %-28s %8.2f s  peak %8.1f MiB  speed ratio direct/ours %.2f  "
          "top-3 variance rel. diff %.1e\n",
          method == "svd" ? "full matrix + BDCSVD" : "full matrix + Gram + eigen",
          std::stod(r.at("seconds")), std::stod(r.at("peak_mib")), std::stod(r.at("seconds")) / t,
          diff);
    }
  }

  const auto& largest = rows.back();
  const double peak = std::stod(largest.at("peak_mib"));
  std::printf("\npeak memory N=%s: %.1f MiB (limit %.0f)\n", largest.at("n").c_str(), peak,
              kLimitMib);
  if (peak > kLimitMib) {
    std::printf("FAIL: peak memory over the limit\n");
    return 1;
  }
  return 0;
}

int benchMain(int argc, char** argv) {
  std::vector<int> sizes = {500, 2000, 8000};
  int pixels = 70000, block = 256, child_n = 0;
  std::string direct, method = "auto";
  std::vector<std::string> methods = {"auto"};
  bool baseline = true;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    auto value = [&]() -> std::string {
      if (a + 1 >= argc) throw Error(arg + " needs a value");
      return argv[++a];
    };
    if (arg == "--quick") {
      sizes = {200, 500};
    } else if (arg == "--sizes") {
      sizes.clear();
      for (double v : parseList(value())) sizes.push_back(int(v));
    } else if (arg == "--pixels") {
      pixels = std::stoi(value());
    } else if (arg == "--block") {
      block = std::stoi(value());
    } else if (arg == "--n") {
      child_n = std::stoi(value());
    } else if (arg == "--direct") {
      direct = value();
    } else if (arg == "--no-baseline") {
      baseline = false;
    } else if (arg == "--method") {
      method = value();
    } else if (arg == "--methods") {
      methods.clear();
      std::stringstream in(value());
      std::string m;
      while (std::getline(in, m, ',')) {
        texturePcaMethodFromName(m);  // a wrong name fails here, not in a child
        methods.push_back(m);
      }
    } else {
      throw Error("unknown argument '" + arg +
                  "' (use --quick, --sizes N1,N2, --pixels P, --block B, --no-baseline, "
                  "--methods M1,M2)");
    }
  }
  if (sizes.empty() || pixels < 1 || block < 1) throw Error("bad --sizes, --pixels or --block");
  if (!direct.empty()) return runDirect(direct, child_n, pixels);
  if (child_n > 0) return runOne(child_n, pixels, block, method);
  if (methods.empty()) throw Error("bad --methods");
  return runAll(sizes, pixels, block, baseline, methods);
}

}  // namespace
}  // namespace aam25d

int main(int argc, char** argv) {
  try {
    return aam25d::benchMain(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aam25d-bench-texture-pca: %s\n", e.what());
    return 1;
  }
}
