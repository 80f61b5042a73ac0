#pragma once
// A small real model for fitter tests, built once by the tools from synthetic stereo captures
// (aam25d-synth -> aam25d-build with the true rig), and synthetic renders of its own instances
// with known parameters. Its contour is fixed (aam25d-build's default; the captures mark the jaw
// at fixed vertices of their face meshes); the sliding contour's tests give it curves
// (common/contour_slide.h contourCurvesOf).
#include <random>
#include <string>
#include <vector>

#include "builder/training_textures.h"
#include "common/model.h"
#include "datasets/model_render.h"

namespace aam25d::test {

// Path of the fixture model; builds it (about 20 s) when it is not there yet. ctest builds it
// first through the fit_model fixture, so parallel tests do not race.
std::string fitFixtureModelPath();
const Model& fitFixtureModel();
// The fixture's training captures seen by camera 1 (cap/faces/cam1/*.png), in name order.
std::vector<std::string> fitFixtureCamera1Images();

// The fixture's camera-1 captures with their landmark files' points, as the builder's texture
// samples (builder/training_textures.h): what an appearance of the fixture is learned from.
std::vector<TextureSample> fitFixtureTextureSamples();

// The fixture's geometry with an appearance of `type`'s channel count: orthonormal modes drawn
// at random, the orthonormalised gain and offset, no coarse levels. For tests of the
// per-sample arithmetic (the normal equations, the steepest-descent images), not for fitting.
Model withFeatureLayout(const Model& grey, FeatureType type);

// The fixture's shape model with an appearance of `type` learned from its training images as
// camera 1 saw them (their landmark files), one level, built in-process. Renders of the grey
// fixture's instances have their true shape and pose in this model too.
const Model& featureFixtureModel(FeatureType type);

// A ground-truth instance: p ~ N(0, (shape_sd * sigma_p)^2), lambda ~ N(0, (app_sd *
// sigma_lambda)^2) on the modes (gain and offset zero), the base pose turned by `yaw_deg`.
ModelInstance randomInstance(const Model& model, std::mt19937& rng, double shape_sd = 0.5,
                             double app_sd = 0.5, double yaw_deg = 0);

// Eqs. 48-49: p + N(0, k sigma_p), lambda + N(0, k sigma_lambda) (modes only).
ModelInstance perturbed(const Model& model, const ModelInstance& truth, double k,
                        std::mt19937& rng);

// The instance rendered over a procedural background, with mild blur and noise.
cv::Mat renderForTest(const Model& model, const ModelInstance& instance, unsigned seed);

}  // namespace aam25d::test
