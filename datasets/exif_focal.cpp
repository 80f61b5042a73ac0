#include "datasets/exif_focal.h"

#include <libexif/exif-data.h>

#include <algorithm>
#include <cmath>
#include <memory>

namespace aam25d {
namespace {

struct ExifDataFree {
  void operator()(ExifData* d) const { exif_data_unref(d); }
};

// The first component of an entry as a number (SHORT, LONG or RATIONAL); nullopt otherwise.
std::optional<double> numberOf(const ExifEntry* e, ExifByteOrder order) {
  if (!e || !e->data || e->components < 1) return std::nullopt;
  switch (e->format) {
    case EXIF_FORMAT_SHORT:
      if (e->size < 2) return std::nullopt;
      return exif_get_short(e->data, order);
    case EXIF_FORMAT_LONG:
      if (e->size < 4) return std::nullopt;
      return exif_get_long(e->data, order);
    case EXIF_FORMAT_RATIONAL: {
      if (e->size < 8) return std::nullopt;
      const ExifRational r = exif_get_rational(e->data, order);
      if (r.denominator == 0) return std::nullopt;
      return static_cast<double>(r.numerator) / r.denominator;
    }
    default:
      return std::nullopt;
  }
}

// Millimetres per FocalPlaneResolutionUnit (EXIF 2.3: 2 inch, the default; 3 cm; and the
// millimetre and micrometre units some cameras write).
double unitMillimetres(std::optional<double> unit) {
  const int u = unit ? static_cast<int>(*unit) : 2;
  if (u == 3) return 10.0;
  if (u == 4) return 1.0;
  if (u == 5) return 0.001;
  return 25.4;
}

}  // namespace

std::optional<double> exifFocalPx(const std::string& path, int width, int height) {
  const std::unique_ptr<ExifData, ExifDataFree> data(exif_data_new_from_file(path.c_str()));
  if (!data) return std::nullopt;
  const ExifByteOrder order = exif_data_get_byte_order(data.get());
  const auto value = [&](ExifTag tag) {
    return numberOf(exif_data_get_entry(data.get(), tag), order);
  };
  const double longer = std::max(width, height);
  const auto plausible = [&](double f) -> std::optional<double> {
    if (std::isfinite(f) && f >= 0.1 * longer && f <= 100 * longer) return f;
    return std::nullopt;
  };
  if (const std::optional<double> f35 = value(EXIF_TAG_FOCAL_LENGTH_IN_35MM_FILM); f35 && *f35 > 0)
    return plausible(*f35 * std::hypot(width, height) / std::hypot(36.0, 24.0));
  const std::optional<double> focal_mm = value(EXIF_TAG_FOCAL_LENGTH);
  const std::optional<double> resolution = value(EXIF_TAG_FOCAL_PLANE_X_RESOLUTION);
  if (!focal_mm || !resolution || *focal_mm <= 0 || *resolution <= 0) return std::nullopt;
  const double px_per_mm =
      *resolution / unitMillimetres(value(EXIF_TAG_FOCAL_PLANE_RESOLUTION_UNIT));
  // The resolution is the sensor image's; a resized copy scales it.
  double scale = 1.0;
  const std::optional<double> sx = value(EXIF_TAG_PIXEL_X_DIMENSION);
  const std::optional<double> sy = value(EXIF_TAG_PIXEL_Y_DIMENSION);
  if (sx && sy && std::max(*sx, *sy) > 0) scale = longer / std::max(*sx, *sy);
  return plausible(*focal_mm * px_per_mm * scale);
}

}  // namespace aam25d
