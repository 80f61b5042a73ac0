#include "datasets/obj_mesh.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

#include "common/error.h"
#include "test_data.h"

namespace aam25d {
namespace {

std::string writeText(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// Expects readObj to throw an Error whose message contains each of `parts`.
void expectObjError(const std::string& path, const std::vector<std::string>& parts) {
  try {
    readObj(path);
    FAIL() << "no error for " << path;
  } catch (const Error& e) {
    const std::string what = e.what();
    for (const std::string& part : parts) EXPECT_NE(what.find(part), std::string::npos) << what;
  }
}

TEST(ObjMesh, ReadsTheCanonicalFace) {
  const TexturedMesh mesh = readObj(test::repoData("canonical_face_model.obj"), 10.0);
  EXPECT_EQ(mesh.vertices.cols(), 468);
  EXPECT_EQ(mesh.triangles.size(), 898u);
  ASSERT_EQ(mesh.uv.size(), 468u);
  for (const Eigen::Vector2d& t : mesh.uv) {
    EXPECT_GE(t.minCoeff(), 0.0);
    EXPECT_LE(t.maxCoeff(), 1.0);
  }
  // Centimetres became millimetres: the face is about 15 cm wide.
  const double width = mesh.vertices.row(0).maxCoeff() - mesh.vertices.row(0).minCoeff();
  EXPECT_NEAR(width, 154.9, 0.1);
  for (const Eigen::Vector3i& t : mesh.triangles) {
    EXPECT_GE(t.minCoeff(), 0);
    EXPECT_LT(t.maxCoeff(), 468);
  }
}

TEST(ObjMesh, SplitsQuadsAndAcceptsAllFaceForms) {
  const std::string dir = test::makeScratchDir("obj");
  const std::string path = writeText(dir, "quad.obj",
                                     "# a square and a triangle\r\n"
                                     "o square\n"
                                     "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 2 2\n"
                                     "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                                     "vn 0 0 1\n"
                                     "s off\n"
                                     "f 1/1/1 2/2/1 3/3/1 4/4/1\n"
                                     "f -3//1 -2//1 -1//1\n");
  const TexturedMesh mesh = readObj(path, 2.0);
  ASSERT_EQ(mesh.vertices.cols(), 5);
  EXPECT_EQ(mesh.vertices.col(2), Eigen::Vector3d(2, 2, 0));  // scaled
  ASSERT_EQ(mesh.triangles.size(), 3u);
  EXPECT_EQ(mesh.triangles[0], Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(mesh.triangles[1], Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(mesh.triangles[2], Eigen::Vector3i(2, 3, 4));
  EXPECT_EQ(mesh.uv[3], Eigen::Vector2d(0, 1));
}

TEST(ObjMesh, BadFilesNameTheFileAndLine) {
  const std::string dir = test::makeScratchDir("obj-bad");
  expectObjError(writeText(dir, "garbage.obj", "v 0 0 0\nv 1 zero 0\n"),
                 {"garbage.obj", "line 2", "vertex"});
  expectObjError(writeText(dir, "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"),
                 {"range.obj", "line 4", "'4'"});
  expectObjError(
      writeText(dir, "uvrange.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n"),
      {"uvrange.obj", "line 5", "texture"});
  expectObjError(writeText(dir, "empty.obj", "# nothing\n"), {"empty.obj", "no vertices"});
  expectObjError(writeText(dir, "nofaces.obj", "v 0 0 0\n"), {"nofaces.obj", "no faces"});
  expectObjError(writeText(dir, "short.obj", "v 0 0 0\nv 1 0 0\nf 1 2\n"),
                 {"short.obj", "line 3", "three"});
  expectObjError(writeText(dir, "record.obj", "v 0 0 0\nbogus 1 2\n"),
                 {"record.obj", "line 2", "bogus"});
  expectObjError(dir + "/missing.obj", {"missing.obj", "cannot open"});
}

}  // namespace
}  // namespace aam25d
