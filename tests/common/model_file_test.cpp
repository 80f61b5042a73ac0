#include "common/model_file.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

#include "common/crc32.h"
#include "common/error.h"
#include "common/model_levels.h"
#include "common/record_file.h"
#include "test_data.h"

namespace aam25d {
namespace {

namespace fs = std::filesystem;

Model makeModel() {
  Model m;
  m.tool_version = "0.1.0";
  m.created = "2026-12-15T00:00:00Z";
  m.landmark_scheme = "custom4";
  m.landmark_count = 4;
  m.training_shapes = 7;
  m.shape_variance_kept = 0.97;
  m.camera.K << 800, 0, 320, 0, 810, 240, 0, 0, 1;
  m.camera.D = Eigen::VectorXd::LinSpaced(5, -0.1, 0.1);
  m.camera.width = 640;
  m.camera.height = 480;
  m.base_pose.t = Eigen::Vector3d(1, 2, 600);
  m.pdm.s0 = Eigen::VectorXd::LinSpaced(12, -30, 30);
  m.pdm.phi = Eigen::MatrixXd::Identity(12, 2);
  m.pdm.variances = Eigen::Vector2d(4.0, 1.5);
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

std::vector<uint8_t> readAll(const std::string& path) { return readFileBytes(path); }

void writeAll(const std::string& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
}

// Re-seals the checksum after an edit, to reach the checks behind it.
void resealChecksum(std::vector<uint8_t>& bytes) {
  const uint32_t crc = crc32(bytes.data() + 32, bytes.size() - 32);
  std::memcpy(bytes.data() + 24, &crc, 4);
}

std::string loadError(const std::string& path) {
  try {
    loadModel(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

class ModelFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::makeScratchDir("model");
    path_ = dir_ + "/face.aam25d";
    saveModel(makeModel(), path_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string dir_, path_;
};

TEST_F(ModelFileTest, RoundTripsBitForBit) {
  const Model loaded = loadModel(path_);
  const Model original = makeModel();
  EXPECT_EQ(loaded.landmark_scheme, original.landmark_scheme);
  EXPECT_EQ(loaded.created, original.created);
  EXPECT_EQ(loaded.pdm.phi, original.pdm.phi);
  EXPECT_EQ(loaded.camera.D, original.camera.D);
  EXPECT_EQ(loaded.triangles.size(), 2u);
  const std::string again = dir_ + "/again.aam25d";
  saveModel(loaded, again);
  EXPECT_EQ(readAll(path_), readAll(again));
}

TEST_F(ModelFileTest, NoTemporaryFilesLeftBehind) {
  size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1u);
}

TEST_F(ModelFileTest, RefusesWrongMagic) {
  auto bytes = readAll(path_);
  bytes[0] = 'X';
  writeAll(path_, bytes);
  EXPECT_NE(loadError(path_).find("wrong magic"), std::string::npos);
  EXPECT_NE(loadError(path_).find(path_), std::string::npos);
}

TEST_F(ModelFileTest, RefusesNewerMajorVersion) {
  auto bytes = readAll(path_);
  bytes[8] = 2;  // major version, little-endian u16
  writeAll(path_, bytes);
  const std::string version =
      "version 2." + std::to_string(kModelFormatMinor) + " is not supported";
  EXPECT_NE(loadError(path_).find(version), std::string::npos) << loadError(path_);
}

TEST_F(ModelFileTest, RefusesChecksumMismatch) {
  auto bytes = readAll(path_);
  bytes[bytes.size() - 3] ^= 0x40;
  writeAll(path_, bytes);
  EXPECT_NE(loadError(path_).find("checksum"), std::string::npos);
}

TEST_F(ModelFileTest, RefusesEveryTruncation) {
  const auto bytes = readAll(path_);
  for (size_t n = 0; n < bytes.size(); n += 7) {
    writeAll(path_, std::vector<uint8_t>(bytes.begin(), bytes.begin() + n));
    const std::string err = loadError(path_);
    EXPECT_NE(err.find("truncated"), std::string::npos) << n << ": " << err;
  }
}

TEST_F(ModelFileTest, RefusesHugeDimensionWithoutAllocating) {
  // Rewrite the meta record's length to 2^60 and re-seal the checksum: must be refused by size.
  auto bytes = readAll(path_);
  const size_t dim_offset = 32 + 2 + 4 + 1 + 1;  // name length, "meta", type, rank
  const uint64_t huge = 1ull << 60;
  std::memcpy(bytes.data() + dim_offset, &huge, 8);
  resealChecksum(bytes);
  writeAll(path_, bytes);
  EXPECT_NE(loadError(path_).find("larger than"), std::string::npos) << loadError(path_);
}

TEST_F(ModelFileTest, RefusesSizesThatDisagree) {
  Model m = makeModel();
  m.pdm.variances = Eigen::Vector3d(1, 2, 3);
  EXPECT_THROW(saveModel(m, dir_ + "/bad.aam25d"), Error);
  EXPECT_FALSE(fs::exists(dir_ + "/bad.aam25d"));
}

// The camera model reads 8 coefficients: a 12 or 14 coefficient distortion (thin prism, tilted
// sensor) would be projected without its extra terms, so it is refused, on writing and on
// reading alike (both validate the same way).
TEST_F(ModelFileTest, RefusesDistortionModelsTheProjectionDoesNotRead) {
  for (int count : {12, 14}) {
    Model m = makeModel();
    m.camera.D = Eigen::VectorXd::Zero(count);
    m.camera.D[8] = 1e-3;
    try {
      saveModel(m, dir_ + "/bad.aam25d");
      ADD_FAILURE() << count << " coefficients accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(std::to_string(count) + " coefficients"),
                std::string::npos)
          << e.what();
    }
    EXPECT_FALSE(fs::exists(dir_ + "/bad.aam25d"));
  }
}

TEST_F(ModelFileTest, RefusesNonFiniteNumbers) {
  auto bytes = readAll(path_);
  // Find the pdm.s0 record and poison its first value.
  const std::string name = "pdm.s0";
  auto it = std::search(bytes.begin(), bytes.end(), name.begin(), name.end());
  ASSERT_NE(it, bytes.end());
  const size_t data = (it - bytes.begin()) + name.size() + 1 + 1 + 8;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::memcpy(bytes.data() + data, &nan, 8);
  resealChecksum(bytes);
  writeAll(path_, bytes);
  EXPECT_NE(loadError(path_).find("non-finite"), std::string::npos) << loadError(path_);
}

TEST_F(ModelFileTest, MissingFileNamesThePath) {
  const std::string err = loadError(dir_ + "/nope.aam25d");
  EXPECT_NE(err.find("nope.aam25d"), std::string::npos);
}

TEST_F(ModelFileTest, KeepsUnknownRecordsOfNewerMinorVersions) {
  Model m = makeModel();
  Record extra;
  extra.type = RecordType::kFloat32;
  extra.dims = {2};
  extra.bytes.assign(8, 0);
  m.extra_records["appearance.future"] = extra;
  saveModel(m, path_);
  const Model loaded = loadModel(path_);
  ASSERT_EQ(loaded.extra_records.count("appearance.future"), 1u);
  EXPECT_EQ(loaded.extra_records.at("appearance.future").bytes.size(), 8u);
}

TEST_F(ModelFileTest, PriorWeightRoundTripsAndIsOptional) {
  EXPECT_FALSE(loadModel(path_).prior_weight.has_value());  // as a format 1.3 file has none
  Model m = makeModel();
  m.prior_weight = 316.25;
  saveModel(m, path_);
  const Model loaded = loadModel(path_);
  ASSERT_TRUE(loaded.prior_weight.has_value());
  EXPECT_EQ(*loaded.prior_weight, 316.25);
  EXPECT_EQ(loaded.format_version, "1." + std::to_string(kModelFormatMinor));
  m.prior_weight = -1;
  EXPECT_THROW(saveModel(m, path_), Error);
}

// Format 1.10: an in-the-wild model's default anchors; absent, no anchors; out of (0, 1] refused.
TEST_F(ModelFileTest, AnchorDeviationRoundTripsAndIsOptional) {
  EXPECT_FALSE(loadModel(path_).anchor_sd.has_value());
  Model m = makeModel();
  m.anchor_sd = 0.01;
  saveModel(m, path_);
  const Model loaded = loadModel(path_);
  ASSERT_TRUE(loaded.anchor_sd.has_value());
  EXPECT_EQ(*loaded.anchor_sd, 0.01);
  for (const double bad : {0.0, -0.1, 1.5, double(NAN)}) {
    m.anchor_sd = bad;
    EXPECT_THROW(saveModel(m, path_), Error) << bad;
  }
}

// Format 1.11: the contour curves round-trip exactly; absent, none; malformed ones refused.
TEST_F(ModelFileTest, ContourCurvesRoundTripAndAreOptional) {
  EXPECT_TRUE(loadModel(path_).contour_curves.empty());
  Model m = makeModel();
  ContourCurve c;
  c.vertex = 1;
  c.centre = Eigen::Vector3d(-12.5, 3.25, 40.125);
  c.outward = Eigen::Vector3d(0.6, 0, 0.8);
  c.forward = Eigen::Vector3d(-0.8, 0, 0.6);
  c.lateral = 61.5;
  c.depth = 44.75;
  c.base_angle = 0.0625;
  m.contour_curves = {c};
  saveModel(m, path_);
  const Model loaded = loadModel(path_);
  ASSERT_EQ(loaded.contour_curves.size(), 1u);
  const ContourCurve& l = loaded.contour_curves[0];
  EXPECT_EQ(l.vertex, 1);
  EXPECT_EQ(l.centre, c.centre);
  EXPECT_EQ(l.outward, c.outward);
  EXPECT_EQ(l.forward, c.forward);
  EXPECT_EQ(l.lateral, c.lateral);
  EXPECT_EQ(l.depth, c.depth);
  EXPECT_EQ(l.base_angle, c.base_angle);
  ContourCurve bad = c;
  bad.vertex = m.vertexCount();
  m.contour_curves = {bad};
  EXPECT_THROW(saveModel(m, path_), Error);
  bad = c;
  bad.depth = 0;
  m.contour_curves = {bad};
  EXPECT_THROW(saveModel(m, path_), Error);
  bad = c;
  bad.forward = bad.outward;
  m.contour_curves = {bad};
  EXPECT_THROW(saveModel(m, path_), Error);
}

TEST_F(ModelFileTest, ReadsAFormat13FileWithoutAPriorWeight) {
  // The same bytes with the minor version set back to 3: what a 1.3 tool wrote.
  std::vector<uint8_t> bytes = readAll(path_);
  RecordFile file = decodeRecordFile(bytes, path_, kModelMagic);
  file.minor = 3;
  writeAll(path_, encodeRecordFile(file));
  const Model loaded = loadModel(path_);
  EXPECT_EQ(loaded.format_version, "1.3");
  EXPECT_FALSE(loaded.prior_weight.has_value());
}

// Format 1.6: one relation per detector; the cascade's keeps its format 1.2 record name, so a
// 1.2-1.5 file's relation reads as the cascade's.
TEST_F(ModelFileTest, BoxRelationsRoundTripPerDetector) {
  Model m = makeModel();
  m.box_relations["haar"] = Eigen::Vector3d(0.01, 0.17, 0.78);
  m.box_relations["dlib"] = Eigen::Vector3d(-0.02, 0.11, 0.87);
  saveModel(m, path_);
  const RecordFile file = decodeRecordFile(readAll(path_), path_, kModelMagic);
  EXPECT_EQ(file.records.count("detector.box_relation"), 1u);
  EXPECT_EQ(file.records.count("detector.dlib.box_relation"), 1u);
  const Model loaded = loadModel(path_);
  ASSERT_EQ(loaded.box_relations.size(), 2u);
  EXPECT_EQ(loaded.box_relations.at("haar"), m.box_relations.at("haar"));
  EXPECT_EQ(loaded.box_relations.at("dlib"), m.box_relations.at("dlib"));
  EXPECT_TRUE(loaded.extra_records.empty());
}

TEST_F(ModelFileTest, RefusesBoxRelationsOfUnknownDetectorsOrWithoutWidth) {
  Model m = makeModel();
  m.box_relations["mtcnn"] = Eigen::Vector3d(0, 0, 1);
  EXPECT_THROW(saveModel(m, path_), Error);
  m.box_relations.clear();
  m.box_relations["dlib"] = Eigen::Vector3d(0, 0.1, 0);
  try {
    saveModel(m, path_);
    FAIL() << "a zero box width was written";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("dlib"), std::string::npos) << e.what();
  }
  m.box_relations["dlib"] = Eigen::Vector2d(0, 0.1);
  EXPECT_THROW(saveModel(m, path_), Error);
  EXPECT_NO_THROW(loadModel(path_)) << "a refused save replaced the file";
}

Model withAppearance() {
  Model m = makeModel();
  m.base_mesh.width = 8;
  m.base_mesh.height = 6;
  m.base_mesh.scale = 0.5;
  m.base_mesh.offset = Eigen::Vector2d(1, 2);
  m.base_mesh.vertices = {{1, 1}, {6, 1}, {6, 4}, {1, 4}};
  for (int y = 1; y <= 4; ++y)
    for (int x = 1; x <= 6; ++x) m.base_mesh.pixels.emplace_back(x, y);
  const int n = static_cast<int>(m.base_mesh.pixels.size());
  m.appearance.mean = Eigen::VectorXd::LinSpaced(n, 10, 200);
  m.appearance.modes = Eigen::MatrixXd::Identity(n, 3);
  m.appearance.variances = Eigen::Vector3d(9, 4, 1);
  m.appearance.gain_offset = Eigen::MatrixXd::Identity(n, 5).rightCols(2);
  m.appearance.variance_kept = 0.93;
  m.appearance.training_textures = 12;
  return m;
}

TEST_F(ModelFileTest, AppearanceRoundTripsBitForBit) {
  saveModel(withAppearance(), path_);
  const Model loaded = loadModel(path_);
  EXPECT_EQ(loaded.appearance.modes, withAppearance().appearance.modes);
  EXPECT_EQ(loaded.appearance.gain_offset, withAppearance().appearance.gain_offset);
  EXPECT_EQ(loaded.base_mesh.pixels, withAppearance().base_mesh.pixels);
  EXPECT_EQ(loaded.base_mesh.offset, Eigen::Vector2d(1, 2));
  EXPECT_EQ(loaded.appearance.training_textures, 12);
  const std::string again = dir_ + "/again.aam25d";
  saveModel(loaded, again);
  EXPECT_EQ(readAll(path_), readAll(again));
}

// The outline band (format 1.9) round trips per level; a model without one writes no band record
// (so 1.8 readers still read it) and loads with band 0.
TEST_F(ModelFileTest, OutlineBandRoundTripsAndIsOptional) {
  saveModel(withAppearance(), path_);
  EXPECT_EQ(decodeRecordFile(readAll(path_), path_, kModelMagic).records.count("base_mesh.band"),
            0u);
  EXPECT_EQ(loadModel(path_).base_mesh.band, 0.0);
  Model m = withAppearance();
  m.base_mesh.band = 1.25;
  saveModel(m, path_);
  EXPECT_EQ(loadModel(path_).base_mesh.band, 1.25);
  m.base_mesh.band = -1;
  EXPECT_THROW(saveModel(m, path_), Error);
}

// Rewrites one record of a saved model file (the checksum recomputed), to reach the reader's
// checks with geometry saveModel would refuse.
void rewriteRecord(const std::string& path, const std::string& name,
                   const std::function<void(Record&)>& edit) {
  RecordFile file = decodeRecordFile(readAll(path), path, kModelMagic);
  edit(file.records.at(name));
  writeAll(path, encodeRecordFile(file));
}

void setDouble(Record& r, size_t index, double value) {
  std::memcpy(r.bytes.data() + 8 * index, &value, 8);
}

// withAppearance() with one coarse level: a 3x2-pixel frame, one shape and one appearance mode.
Model withCoarseLevel() {
  Model m = withAppearance();
  CoarseLevel l;
  l.shape_modes = 1;
  l.image_blur = 1.25;
  l.base_mesh.width = 5;
  l.base_mesh.height = 4;
  l.base_mesh.scale = 0.25;
  l.base_mesh.offset = Eigen::Vector2d(0.5, 1);
  l.base_mesh.band = 0.75;
  l.base_mesh.vertices = {{1, 1}, {3.5, 1}, {3.5, 2.5}, {1, 2.5}};
  for (int y = 1; y <= 2; ++y)
    for (int x = 1; x <= 3; ++x) l.base_mesh.pixels.emplace_back(x, y);
  l.appearance.mean = Eigen::VectorXd::LinSpaced(6, 20, 120);
  l.appearance.modes = Eigen::MatrixXd::Identity(6, 1);
  l.appearance.variances = Eigen::VectorXd::Constant(1, 7);
  l.appearance.gain_offset = Eigen::MatrixXd::Identity(6, 3).rightCols(2);
  l.appearance.robust_scale = Eigen::VectorXd::Constant(6, 3.5);
  l.appearance.variance_kept = 0.8;
  l.appearance.training_textures = 12;
  m.coarse_levels.push_back(l);
  return m;
}

TEST_F(ModelFileTest, CoarseLevelsRoundTripBitForBit) {
  const Model m = withCoarseLevel();
  saveModel(m, path_);
  const Model loaded = loadModel(path_);
  ASSERT_EQ(loaded.coarse_levels.size(), 1u);
  const CoarseLevel& l = loaded.coarse_levels[0];
  EXPECT_EQ(l.shape_modes, 1);
  EXPECT_EQ(l.image_blur, 1.25);
  EXPECT_EQ(l.base_mesh.pixels, m.coarse_levels[0].base_mesh.pixels);
  EXPECT_EQ(l.base_mesh.offset, Eigen::Vector2d(0.5, 1));
  EXPECT_EQ(l.appearance.mean, m.coarse_levels[0].appearance.mean);
  EXPECT_EQ(l.appearance.robust_scale, m.coarse_levels[0].appearance.robust_scale);
  EXPECT_EQ(l.appearance.variance_kept, 0.8);
  EXPECT_EQ(l.appearance.training_textures, 12);
  EXPECT_EQ(l.base_mesh.band, 0.75);
  EXPECT_TRUE(loaded.extra_records.empty());
  EXPECT_EQ(loaded.appearance.mean, m.appearance.mean);  // the finest level is untouched
  const std::string again = dir_ + "/again.aam25d";
  saveModel(loaded, again);
  EXPECT_EQ(readAll(path_), readAll(again));
}

// levelModel copies every member but the textures (untexturedCopy): the finest level of a model
// with every optional member set saves to the model's own bytes without its coarse levels, and
// a coarse level to the whole copy with that level's mesh, appearance and shape modes.
TEST_F(ModelFileTest, ALevelsModelKeepsEveryMemberButTheOtherLevelsTextures) {
  Model m = withCoarseLevel();
  m.prior_weight = 316.25;
  m.anchor_sd = 0.01;
  m.box_relations["dlib"] = Eigen::Vector3d(-0.02, 0.11, 0.87);
  ContourCurve c;
  c.vertex = 1;
  c.outward = Eigen::Vector3d(0.6, 0, 0.8);
  c.forward = Eigen::Vector3d(-0.8, 0, 0.6);
  c.lateral = 61.5;
  c.depth = 44.75;
  m.contour_curves = {c};
  Record extra;
  extra.type = RecordType::kFloat32;
  extra.dims = {2};
  extra.bytes.assign(8, 1);
  m.extra_records["appearance.future"] = extra;
  const auto bytesOf = [&](const Model& model, const std::string& name) {
    const std::string path = dir_ + "/" + name + ".aam25d";
    saveModel(model, path);
    return readAll(path);
  };
  Model finest = m;
  finest.coarse_levels.clear();
  EXPECT_EQ(bytesOf(levelModel(m, 1), "finest"), bytesOf(finest, "finest_reference"));
  Model coarse = finest;
  coarse.base_mesh = m.coarse_levels[0].base_mesh;
  coarse.appearance = m.coarse_levels[0].appearance;
  coarse.pdm.phi = m.pdm.phi.leftCols(1);
  coarse.pdm.variances = m.pdm.variances.head(1);
  EXPECT_EQ(bytesOf(levelModel(m, 0), "coarse"), bytesOf(coarse, "coarse_reference"));
  const Model untextured = untexturedCopy(m);
  EXPECT_EQ(untextured.appearance.mean.size(), 0);
  EXPECT_TRUE(untextured.coarse_levels.empty());
}

TEST_F(ModelFileTest, RefusesCoarseLevelsThatDisagree) {
  Model m = withCoarseLevel();
  m.coarse_levels[0].shape_modes = 3;  // the shape model has 2
  EXPECT_THROW(saveModel(m, dir_ + "/bad.aam25d"), Error);
  m = withCoarseLevel();
  m.coarse_levels[0].appearance.mean.conservativeResize(5);
  EXPECT_THROW(saveModel(m, dir_ + "/bad.aam25d"), Error);
  m = withCoarseLevel();
  m.coarse_levels.push_back(m.coarse_levels[0]);  // a level no smaller than the one above it
  EXPECT_THROW(saveModel(m, dir_ + "/bad.aam25d"), Error);
  m = withCoarseLevel();
  m.coarse_levels[0].image_blur = -1;
  EXPECT_THROW(saveModel(m, dir_ + "/bad.aam25d"), Error);
  EXPECT_FALSE(fs::exists(dir_ + "/bad.aam25d"));

  // A file whose level lacks a record, or names a fractional mode count: the file, the record.
  saveModel(withCoarseLevel(), path_);
  RecordFile file = decodeRecordFile(readAll(path_), path_, kModelMagic);
  file.records.erase("coarse1.appearance.modes");
  file.order.erase(std::find(file.order.begin(), file.order.end(), "coarse1.appearance.modes"));
  writeAll(path_, encodeRecordFile(file));
  std::string err = loadError(path_);
  EXPECT_NE(err.find(path_), std::string::npos) << err;
  EXPECT_NE(err.find("missing record 'coarse1.appearance.modes'"), std::string::npos) << err;
  saveModel(withCoarseLevel(), path_);
  rewriteRecord(path_, "coarse1.level", [](Record& r) { setDouble(r, 0, 0.5); });
  err = loadError(path_);
  EXPECT_NE(err.find("non-integer"), std::string::npos) << err;
}

TEST_F(ModelFileTest, RefusesAppearanceSizesThatDisagree) {
  Model m = withAppearance();
  m.appearance.mean.conservativeResize(m.appearance.mean.size() - 1);
  EXPECT_THROW(saveModel(m, dir_ + "/bad.aam25d"), Error);
  m = withAppearance();
  m.base_mesh.pixels.push_back({100, 100});
  EXPECT_THROW(saveModel(m, dir_ + "/bad.aam25d"), Error);
  EXPECT_FALSE(fs::exists(dir_ + "/bad.aam25d"));
}

// A vertex at 3e9 passed the finite check and reached undefined behaviour in makeTextureFrame's
// float-to-int cast (UBSan: "3e+09 is outside the range of representable values of type 'int'").
TEST_F(ModelFileTest, RefusesABaseMeshVertexFarOutsideTheFrame) {
  saveModel(withAppearance(), path_);
  rewriteRecord(path_, "base_mesh.vertices", [](Record& r) { setDouble(r, 0, 3e9); });
  const std::string err = loadError(path_);
  EXPECT_NE(err.find(path_), std::string::npos) << err;
  EXPECT_NE(err.find("base mesh vertex 0"), std::string::npos) << err;
  EXPECT_NE(err.find("outside the 8x6 texture frame"), std::string::npos) << err;
}

TEST_F(ModelFileTest, RefusesABaseMeshWithoutArea) {
  saveModel(withAppearance(), path_);
  rewriteRecord(path_, "base_mesh.vertices", [](Record& r) {
    for (size_t i = 0; i < 8; ++i) setDouble(r, i, 2.0);  // all four vertices at (2, 2)
  });
  const std::string err = loadError(path_);
  EXPECT_NE(err.find(path_), std::string::npos) << err;
  EXPECT_NE(err.find("cover no texture frame pixels"), std::string::npos) << err;
}

TEST_F(ModelFileTest, RefusesATriangleThatRepeatsAVertex) {
  rewriteRecord(path_, "mesh.triangles", [](Record& r) {
    const int32_t first = 0;
    std::memcpy(r.bytes.data() + 4, &first, 4);  // triangle (0, 1, 2) -> (0, 0, 2)
  });
  const std::string err = loadError(path_);
  EXPECT_NE(err.find(path_), std::string::npos) << err;
  EXPECT_NE(err.find("repeats vertex 0"), std::string::npos) << err;
}

TEST(Crc32, MatchesTheStandardCheckValue) {
  const char* text = "123456789";
  EXPECT_EQ(crc32(text, 9), 0xCBF43926u);
}

// Format 1.7: a feature model's appearance vectors hold every channel (channel-major).
Model withChannels(FeatureType type) {
  Model m = withCoarseLevel();
  m.features = type;
  const int C = featureChannels(type);
  auto stack = [C](AppearanceModel& a) {
    const Eigen::Index n = a.mean.size();
    const Eigen::VectorXd mean = a.mean, scale = a.robust_scale;
    const Eigen::MatrixXd modes = a.modes, go = a.gain_offset;
    a.mean.resize(C * n);
    a.modes.resize(C * n, modes.cols());
    a.gain_offset.resize(C * n, 2);
    a.robust_scale.resize(scale.size() ? C * n : 0);
    for (int c = 0; c < C; ++c) {
      a.mean.segment(c * n, n) = mean / 255.0 - Eigen::VectorXd::Constant(n, 0.1 * c);
      a.modes.middleRows(c * n, n) = modes / std::sqrt(double(C));
      a.gain_offset.middleRows(c * n, n) = go / std::sqrt(double(C));
      if (scale.size()) a.robust_scale.segment(c * n, n) = scale / 100.0;
    }
  };
  stack(m.appearance);
  stack(m.coarse_levels[0].appearance);
  return m;
}

TEST_F(ModelFileTest, FeatureModelsRoundTripBitForBitPerType) {
  for (FeatureType type : {FeatureType::kGrey, FeatureType::kIgo, FeatureType::kDsift}) {
    SCOPED_TRACE(featureName(type));
    const Model m = withChannels(type);
    saveModel(m, path_);
    const Model loaded = loadModel(path_);
    EXPECT_EQ(loaded.features, type);
    EXPECT_EQ(loaded.channelCount(), featureChannels(type));
    EXPECT_EQ(loaded.appearance.mean.size(),
              featureChannels(type) * static_cast<Eigen::Index>(loaded.base_mesh.pixels.size()));
    EXPECT_EQ(loaded.appearance.modes, m.appearance.modes);
    EXPECT_EQ(loaded.coarse_levels[0].appearance.mean, m.coarse_levels[0].appearance.mean);
    EXPECT_EQ(loaded.coarse_levels[0].appearance.robust_scale,
              m.coarse_levels[0].appearance.robust_scale);
    const std::string again = dir_ + "/again.aam25d";
    saveModel(loaded, again);
    EXPECT_EQ(readAll(path_), readAll(again));
  }
}

// A model whose vectors do not hold channels x pixels values is refused on save and on load.
TEST_F(ModelFileTest, RefusesAppearanceOfTheWrongChannelCount) {
  Model m = withChannels(FeatureType::kIgo);
  m.features = FeatureType::kDsift;  // 8 channels declared, 2 stored
  EXPECT_THROW(saveModel(m, path_), Error);
  saveModel(withChannels(FeatureType::kIgo), path_);
  rewriteRecord(path_, "meta", [](Record& r) {
    std::string text(r.bytes.begin(), r.bytes.end());
    text.replace(text.find("\"igo\""), 5, "\"dsift\"");
    r.bytes.assign(text.begin(), text.end());
    r.dims = {r.bytes.size()};
  });
  try {
    loadModel(path_);
    FAIL() << "a 2-channel appearance read as 8 channels";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(path_), std::string::npos) << e.what();
  }
}

// What a 1.6 tool wrote (no "features" in the meta record) reads as grey; a feature type this
// version does not know (a newer minor's) is refused with a message naming it and the file.
TEST_F(ModelFileTest, ReadsAFormat16FileAsGreyAndRefusesUnknownFeatures) {
  saveModel(withAppearance(), path_);
  RecordFile file = decodeRecordFile(readAll(path_), path_, kModelMagic);
  file.minor = 6;
  Record& meta = file.records.at("meta");
  std::string text(meta.bytes.begin(), meta.bytes.end());
  const size_t at = text.find(",\"features\":\"grey\"");
  ASSERT_NE(at, std::string::npos) << text;
  const std::string without = std::string(text).erase(at, std::strlen(",\"features\":\"grey\""));
  meta.bytes.assign(without.begin(), without.end());
  meta.dims = {meta.bytes.size()};
  writeAll(path_, encodeRecordFile(file));
  const Model loaded = loadModel(path_);
  EXPECT_EQ(loaded.format_version, "1.6");
  EXPECT_EQ(loaded.features, FeatureType::kGrey);
  EXPECT_EQ(loaded.appearance.mean, withAppearance().appearance.mean);

  std::string future = text;
  future.replace(future.find("\"grey\""), 6, "\"lbp16\"");
  meta.bytes.assign(future.begin(), future.end());
  meta.dims = {meta.bytes.size()};
  file.minor = 9;
  writeAll(path_, encodeRecordFile(file));
  try {
    loadModel(path_);
    FAIL() << "an unknown feature type was read";
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("lbp16"), std::string::npos) << what;
    EXPECT_NE(what.find(path_), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace aam25d
