#include "common/statistics.h"

#include <algorithm>
#include <cmath>

namespace aam25d {

double median(std::vector<double> values) {
  if (values.empty()) return NAN;
  const size_t half = values.size() / 2;
  std::nth_element(values.begin(), values.begin() + half, values.end());
  const double upper = values[half];
  if (values.size() % 2) return upper;
  return 0.5 * (*std::max_element(values.begin(), values.begin() + half) + upper);
}

}  // namespace aam25d
