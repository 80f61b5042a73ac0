#pragma once
// Training textures: training images backward-warped into the texture frame through the
// projection of their 3D shapes, served one at a time to the low-memory texture PCA.
#include <cstdio>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "builder/stereo_shapes.h"
#include "builder/texture_blocks.h"
#include "builder/texture_pca.h"
#include "common/features.h"
#include "common/rig.h"
#include "common/texture_frame.h"

namespace aam25d {

// One training texture: an image and where the mesh vertices lie in it.
// TextureSample::view of a photograph of an unknown camera (aam25d-build --photos): no camera of
// the model or its rig.
inline constexpr int kPhotographView = -1;

struct TextureSample {
  std::string image;
  std::vector<Eigen::Vector2d> vertices;  // image pixels of the mesh vertices
  int view = 0;  // rig camera that took the image (0: the model's camera; kPhotographView)
  // The training shape (person) the image shows, for leave-persons-out selections
  // (builder/prior_selection.h); -1: none.
  int group = -1;
};

// Evenly spread picks of at most `count` of the indices (all of them when there are fewer).
std::vector<int> evenlySpread(const std::vector<int>& indices, int count);

// The indices of the samples taken by the model's own camera (view 0).
std::vector<int> ownCameraSamples(const std::vector<TextureSample>& samples);

// Every view of every triangulated frame: the frame's 3D shape (camera 1) moved into camera c
// and projected by it (distortion included); a sample's group is its frame's index.
std::vector<TextureSample> stereoTextureSamples(const Rig& rig,
                                                const std::vector<TriangulatedFrame>& frames);

// Sample s's image warped into the frame (see WarpedTextureSource); *outside (may be null) counts
// the frame pixels whose source lies outside the image.
Eigen::VectorXf warpedTexture(const TextureFrame& frame, const TextureSample& s, double image_blur,
                              FeatureType features, int* outside = nullptr);

// Warps each sample's image on first use and keeps the result in an unnamed temporary file, so
// the PCA's later passes read floats back instead of decoding images again, and memory stays
// at one texture. A sample whose mesh leaves the image is still used (border pixels repeat),
// and counted in `outsideSamples()`. `image_blur` > 0: the images are smoothed first, as a
// coarse level's fit smooths them (common/model_levels.h); then their feature images are
// computed (common/features.h) and warped, every channel.
class WarpedTextureSource : public TextureSource {
 public:
  WarpedTextureSource(const TextureFrame& frame, std::vector<TextureSample> samples,
                      double image_blur = 0, FeatureType features = FeatureType::kGrey);
  ~WarpedTextureSource() override;
  int count() const override { return static_cast<int>(samples_.size()); }
  int pixels() const override { return frame_.pixelCount() * featureChannels(features_); }
  void texture(int i, Eigen::VectorXf* out) override;
  int outsideSamples() const { return outside_samples_; }

 private:
  const TextureFrame& frame_;
  std::vector<TextureSample> samples_;
  double image_blur_ = 0;
  FeatureType features_ = FeatureType::kGrey;
  std::vector<bool> cached_;
  std::FILE* cache_ = nullptr;
  int outside_samples_ = 0;
};

// What a texture frame is made from: makeTextureFrame's arguments, which travel where a frame
// does not.
struct TextureFrameSpec {
  std::vector<Eigen::Vector2d> vertices;
  std::vector<Eigen::Vector3i> triangles;
  int width = 0, height = 0;
  double band = 0;
  TextureFrame frame() const;
};

// The warped training textures of one texture frame as the texture PCA's blocks, and how many
// of them reached beyond their image.
class WarpedTextureBlocks : public TextureBlocks {
 public:
  virtual int outsideSamples() const = 0;
};

// Where a build's textures are warped and its PCA passes run. Empty (AppearanceOptions'
// default): here, by localWarpedTextureBlocks; python/aam25d_dask_build.py gives one that
// warps and keeps the blocks on a Dask cluster's workers.
using WarpedTextureBlocksFactory = std::function<std::unique_ptr<WarpedTextureBlocks>(
    const TextureFrameSpec& frame, const std::vector<TextureSample>& samples, double image_blur,
    FeatureType features, int block_size, const SourceTextureBlocks::Progress& progress)>;

// A WarpedTextureSource in blocks of `block_size` (SourceTextureBlocks).
std::unique_ptr<WarpedTextureBlocks> localWarpedTextureBlocks(
    const TextureFrameSpec& frame, const std::vector<TextureSample>& samples, double image_blur,
    FeatureType features, int block_size, const SourceTextureBlocks::Progress& progress);

}  // namespace aam25d
