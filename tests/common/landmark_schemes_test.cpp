#include "common/landmark_schemes.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "common/landmarks.h"

namespace aam25d {
namespace {

TEST(LandmarkSchemes, RowsAreConsistent) {
  std::set<std::string> names;
  for (const LandmarkScheme& s : landmarkSchemes()) {
    EXPECT_TRUE(names.insert(s.name).second) << "two rows named " << s.name;
    std::set<int> eye_points;
    for (const std::vector<int>& eye : s.eyes)
      for (int i : eye) {
        EXPECT_TRUE(i >= 0 && i < static_cast<int>(s.count)) << s.name << " eye point " << i;
        EXPECT_TRUE(eye_points.insert(i).second) << s.name << " eye point " << i << " twice";
      }
    for (int i : s.contour) {
      EXPECT_TRUE(i >= 0 && i < static_cast<int>(s.count)) << s.name << " contour point " << i;
      EXPECT_EQ(eye_points.count(i), 0u)
          << s.name << " point " << i << " on the contour and an eye";
    }
    EXPECT_EQ(schemeForCount(s.count), s.name);
    EXPECT_EQ(findLandmarkScheme(s.name, s.count), &s);
  }
}

TEST(LandmarkSchemes, SharedIbug68PointsAreDistinctAndInRange) {
  for (const LandmarkScheme& s : landmarkSchemes()) {
    std::set<int> own, ibug;
    for (const auto& [i, j] : s.ibug68_shared) {
      EXPECT_TRUE(i >= 0 && i < static_cast<int>(s.count)) << s.name << " point " << i;
      EXPECT_TRUE(j >= 0 && j < 68) << s.name << " iBUG point " << j;
      EXPECT_TRUE(own.insert(i).second) << s.name << " point " << i << " twice";
      EXPECT_TRUE(ibug.insert(j).second) << s.name << " iBUG point " << j << " twice";
    }
  }
  EXPECT_EQ(sharedWithIbug68("ibug68", 68).size(), 68u);
  // IMM: eye corners, mouth corners, lip centres, subnasale, chin; the eye corners belong to
  // the scheme's eye outlines, the chin to its contour.
  const std::vector<std::pair<int, int>> imm = sharedWithIbug68("imm58", 58);
  ASSERT_EQ(imm.size(), 10u);
  const LandmarkScheme* row = findLandmarkScheme("imm58", 58);
  for (const auto& [i, j] : imm) {
    auto has = [&](const std::vector<int>& group) {
      return std::count(group.begin(), group.end(), i) == 1;
    };
    if (j >= 36 && j <= 41) {
      EXPECT_TRUE(has(row->eyes[0])) << i;
    } else if (j >= 42 && j <= 47) {
      EXPECT_TRUE(has(row->eyes[1])) << i;
    } else if (j == 8) {
      EXPECT_TRUE(has(row->contour)) << i;
    }
  }
  EXPECT_TRUE(sharedWithIbug68("custom5", 5).empty());
}

TEST(LandmarkSchemes, KnownSchemesAsBefore) {
  EXPECT_EQ(schemeForCount(68), "ibug68");
  EXPECT_EQ(schemeForCount(58), "imm58");
  EXPECT_EQ(schemeForCount(5), "custom5");
  const std::vector<std::vector<int>> ibug_eyes = {{36, 37, 38, 39, 40, 41},
                                                   {42, 43, 44, 45, 46, 47}};
  EXPECT_EQ(eyeLandmarkGroups("ibug68", 68), ibug_eyes);
  const std::vector<std::vector<int>> imm_eyes = {{21, 22, 23, 24, 25, 26, 27, 28},
                                                  {13, 14, 15, 16, 17, 18, 19, 20}};
  EXPECT_EQ(eyeLandmarkGroups("imm58", 58), imm_eyes);
  EXPECT_TRUE(eyeLandmarkGroups("ibug68", 58).empty());  // the count must match too
  EXPECT_TRUE(eyeLandmarkGroups("custom5", 5).empty());
  EXPECT_EQ(findLandmarkScheme("ibug68", 68)->contour.size(), 17u);
  EXPECT_EQ(findLandmarkScheme("imm58", 58)->contour.size(), 13u);
  EXPECT_EQ(findLandmarkScheme("imm58", 68), nullptr);
}

}  // namespace
}  // namespace aam25d
