#include "builder/training_textures.h"

#include "common/error.h"
#include "common/image_file.h"
#include "common/model_levels.h"
#include "common/pdm.h"
#include "common/warp.h"

namespace aam25d {

std::vector<int> evenlySpread(const std::vector<int>& indices, int count) {
  if (static_cast<int>(indices.size()) <= count) return indices;
  std::vector<int> out;
  for (int i = 0; i < count; ++i) out.push_back(indices[size_t(i) * indices.size() / count]);
  return out;
}

std::vector<int> ownCameraSamples(const std::vector<TextureSample>& samples) {
  std::vector<int> own;
  for (size_t i = 0; i < samples.size(); ++i)
    if (samples[i].view == 0) own.push_back(static_cast<int>(i));
  return own;
}

std::vector<TextureSample> stereoTextureSamples(const Rig& rig,
                                                const std::vector<TriangulatedFrame>& frames) {
  std::vector<TextureSample> samples;
  for (size_t k = 0; k < frames.size(); ++k) {
    const TriangulatedFrame& f = frames[k];
    for (size_t c = 0; c < rig.size() && c < f.images.size(); ++c) {
      if (f.images[c].empty()) continue;
      samples.push_back({f.images[c], projectPoints(rig.cameras[c], rig.poses[c], f.points),
                         static_cast<int>(c), static_cast<int>(k)});
    }
  }
  return samples;
}

Eigen::VectorXf warpedTexture(const TextureFrame& frame, const TextureSample& s, double image_blur,
                              FeatureType features, int* outside) {
  const cv::Mat image = readImageFile(s.image, ImageMode::kGrey);
  int outside_pixels = 0;
  Eigen::VectorXf t =
      warpToFrame(featureImage(levelImage(toGreyFloat(image), image_blur), features), frame,
                  s.vertices, &outside_pixels);
  if (outside) *outside = outside_pixels;
  return t;
}

WarpedTextureSource::WarpedTextureSource(const TextureFrame& frame,
                                         std::vector<TextureSample> samples, double image_blur,
                                         FeatureType features)
    : frame_(frame),
      samples_(std::move(samples)),
      image_blur_(image_blur),
      features_(features),
      cached_(samples_.size(), false) {
  cache_ = std::tmpfile();
  if (!cache_) throw Error("cannot create a temporary file for the warped textures");
}

WarpedTextureSource::~WarpedTextureSource() {
  if (cache_) std::fclose(cache_);
}

void WarpedTextureSource::texture(int i, Eigen::VectorXf* out) {
  const long bytes = static_cast<long>(pixels()) * static_cast<long>(sizeof(float));
  out->resize(pixels());
  if (cached_[i]) {
    if (std::fseek(cache_, i * bytes, SEEK_SET) != 0 ||
        std::fread(out->data(), 1, bytes, cache_) != static_cast<size_t>(bytes))
      throw Error("cannot read back a warped texture from the temporary file");
    return;
  }
  int outside = 0;
  *out = warpedTexture(frame_, samples_[i], image_blur_, features_, &outside);
  if (outside > 0) ++outside_samples_;
  if (std::fseek(cache_, i * bytes, SEEK_SET) != 0 ||
      std::fwrite(out->data(), 1, bytes, cache_) != static_cast<size_t>(bytes))
    throw Error("cannot write a warped texture to the temporary file (disk full?)");
  cached_[i] = true;
}

TextureFrame TextureFrameSpec::frame() const {
  return makeTextureFrame(vertices, triangles, width, height, band);
}

namespace {

// The source and its blocks, which refer to it, kept together.
class LocalWarpedTextureBlocks : public WarpedTextureBlocks {
 public:
  LocalWarpedTextureBlocks(const TextureFrameSpec& spec, const std::vector<TextureSample>& samples,
                           double image_blur, FeatureType features, int block_size,
                           const SourceTextureBlocks::Progress& progress)
      : frame_(spec.frame()),
        source_(frame_, samples, image_blur, features),
        blocks_(source_, block_size, progress) {}
  int count() const override { return blocks_.count(); }
  int pixels() const override { return blocks_.pixels(); }
  Eigen::VectorXd sum() override { return blocks_.sum(); }
  Eigen::MatrixXd gram(const Eigen::VectorXd& mean) override { return blocks_.gram(mean); }
  Eigen::MatrixXd times(const Eigen::VectorXd& mean, const Eigen::MatrixXd& w,
                        double* sum_squares) override {
    return blocks_.times(mean, w, sum_squares);
  }
  Eigen::MatrixXd powerStep(const Eigen::VectorXd& mean, const Eigen::MatrixXd& q) override {
    return blocks_.powerStep(mean, q);
  }
  Eigen::MatrixXd projectedGram(const Eigen::VectorXd& mean, const Eigen::MatrixXd& q) override {
    return blocks_.projectedGram(mean, q);
  }
  long long reads() const override { return blocks_.reads(); }
  int outsideSamples() const override { return source_.outsideSamples(); }

 private:
  TextureFrame frame_;
  WarpedTextureSource source_;
  SourceTextureBlocks blocks_;
};

}  // namespace

std::unique_ptr<WarpedTextureBlocks> localWarpedTextureBlocks(
    const TextureFrameSpec& frame, const std::vector<TextureSample>& samples, double image_blur,
    FeatureType features, int block_size, const SourceTextureBlocks::Progress& progress) {
  return std::make_unique<LocalWarpedTextureBlocks>(frame, samples, image_blur, features,
                                                    block_size, progress);
}

}  // namespace aam25d
