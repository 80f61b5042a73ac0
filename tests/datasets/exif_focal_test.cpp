#include "datasets/exif_focal.h"

#include <gtest/gtest.h>
#include <libexif/exif-data.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "test_data.h"

namespace aam25d {
namespace {

// One entry of `format` in the EXIF IFD, its value written by the caller.
ExifEntry* addEntry(ExifData* data, ExifTag tag, ExifFormat format) {
  ExifMem* mem = exif_mem_new_default();
  ExifEntry* e = exif_entry_new_mem(mem);
  const unsigned size = exif_format_get_size(format);
  e->data = static_cast<unsigned char*>(exif_mem_alloc(mem, size));
  e->size = size;
  e->tag = tag;
  e->components = 1;
  e->format = format;
  exif_content_add_entry(data->ifd[EXIF_IFD_EXIF], e);
  exif_mem_unref(mem);
  exif_entry_unref(e);
  return e;
}

struct Stated {
  int focal_35mm = 0;                         // 0: no FocalLengthIn35mmFilm
  double focal_mm = 0, plane_resolution = 0;  // 0: none
  int resolution_unit = 0;                    // 0: none (the default, inches)
  int sensor_width = 0, sensor_height = 0;    // 0: no PixelX/YDimension
};

// A JPEG of a width x height grey image with an APP1 segment holding `stated`.
void writeJpegWithExif(const std::string& path, int width, int height, const Stated& stated) {
  std::vector<uchar> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", cv::Mat(height, width, CV_8UC1, cv::Scalar(128)), jpeg));
  ExifData* data = exif_data_new();
  exif_data_set_byte_order(data, EXIF_BYTE_ORDER_INTEL);
  const ExifByteOrder order = EXIF_BYTE_ORDER_INTEL;
  if (stated.focal_35mm)
    exif_set_short(addEntry(data, EXIF_TAG_FOCAL_LENGTH_IN_35MM_FILM, EXIF_FORMAT_SHORT)->data,
                   order, stated.focal_35mm);
  const auto rational = [&](ExifTag tag, double value) {
    exif_set_rational(addEntry(data, tag, EXIF_FORMAT_RATIONAL)->data, order,
                      {static_cast<ExifLong>(std::lround(value * 1000)), 1000});
  };
  if (stated.focal_mm) rational(EXIF_TAG_FOCAL_LENGTH, stated.focal_mm);
  if (stated.plane_resolution) rational(EXIF_TAG_FOCAL_PLANE_X_RESOLUTION, stated.plane_resolution);
  if (stated.resolution_unit)
    exif_set_short(addEntry(data, EXIF_TAG_FOCAL_PLANE_RESOLUTION_UNIT, EXIF_FORMAT_SHORT)->data,
                   order, stated.resolution_unit);
  if (stated.sensor_width) {
    exif_set_long(addEntry(data, EXIF_TAG_PIXEL_X_DIMENSION, EXIF_FORMAT_LONG)->data, order,
                  stated.sensor_width);
    exif_set_long(addEntry(data, EXIF_TAG_PIXEL_Y_DIMENSION, EXIF_FORMAT_LONG)->data, order,
                  stated.sensor_height);
  }
  unsigned char* bytes = nullptr;
  unsigned int length = 0;
  exif_data_save_data(data, &bytes, &length);
  exif_data_unref(data);
  ASSERT_GT(length, 6u);
  // SOI, then APP1 (its length counts its own two bytes), then the rest of OpenCV's file.
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(jpeg.data()), 2);
  const unsigned segment = length + 2;
  const char header[4] = {char(0xFF), char(0xE1), char(segment >> 8), char(segment & 0xFF)};
  out.write(header, 4);
  out.write(reinterpret_cast<const char*>(bytes), length);
  out.write(reinterpret_cast<const char*>(jpeg.data()) + 2, jpeg.size() - 2);
  std::free(bytes);
  ASSERT_TRUE(out.good());
}

// The 35 mm equivalent: 28 mm on a 4000 x 3000 photograph is 28 / 43.27 of its 5000 px diagonal.
TEST(ExifFocal, ReadsThe35mmEquivalentFocalLength) {
  const std::string dir = test::makeScratchDir("exif-focal");
  writeJpegWithExif(dir + "/phone.jpg", 400, 300, {28});
  const std::optional<double> f = exifFocalPx(dir + "/phone.jpg", 4000, 3000);
  ASSERT_TRUE(f.has_value());
  EXPECT_NEAR(*f, 28 * 5000 / std::hypot(36.0, 24.0), 1e-9);
  // The file itself decodes, EXIF and all.
  EXPECT_EQ(cv::imread(dir + "/phone.jpg", cv::IMREAD_GRAYSCALE).cols, 400);
}

// FocalLength with the focal plane's resolution: 5 mm at 200 px/mm (5080 per inch) on a sensor
// image of 2000 x 1500, decoded at 500 x 375: 1000 px scaled by a quarter.
TEST(ExifFocal, ReadsTheFocalLengthAndTheFocalPlaneResolution) {
  const std::string dir = test::makeScratchDir("exif-focal-plane");
  writeJpegWithExif(dir + "/camera.jpg", 500, 375, {0, 5.0, 5080, 2, 2000, 1500});
  const std::optional<double> f = exifFocalPx(dir + "/camera.jpg", 500, 375);
  ASSERT_TRUE(f.has_value());
  EXPECT_NEAR(*f, 250, 0.1);
  // Centimetres, no sensor size: 5 mm at 2000 px/cm.
  writeJpegWithExif(dir + "/cm.jpg", 500, 375, {0, 5.0, 2000, 3});
  ASSERT_TRUE(exifFocalPx(dir + "/cm.jpg", 2000, 1500).has_value());
  EXPECT_NEAR(*exifFocalPx(dir + "/cm.jpg", 2000, 1500), 1000, 0.1);
}

// No EXIF data, a focal length without the resolution, a value no lens has, a file that is not
// there: nothing stated.
TEST(ExifFocal, StatesNothingWithoutAUsableFocalLength) {
  const std::string dir = test::makeScratchDir("exif-focal-none");
  ASSERT_TRUE(cv::imwrite(dir + "/plain.jpg", cv::Mat(30, 40, CV_8UC1, cv::Scalar(7))));
  EXPECT_FALSE(exifFocalPx(dir + "/plain.jpg", 40, 30).has_value());
  writeJpegWithExif(dir + "/lens.jpg", 40, 30, {0, 5.0});
  EXPECT_FALSE(exifFocalPx(dir + "/lens.jpg", 40, 30).has_value());
  writeJpegWithExif(dir + "/absurd.jpg", 40, 30, {60000});
  EXPECT_FALSE(exifFocalPx(dir + "/absurd.jpg", 40, 30).has_value());
  EXPECT_FALSE(exifFocalPx(dir + "/missing.jpg", 40, 30).has_value());
}

}  // namespace
}  // namespace aam25d
