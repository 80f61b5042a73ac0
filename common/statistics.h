#pragma once
// Order statistics shared by the builder, the benchmarks and the experiment drivers.

#include <vector>

namespace aam25d {

// The median (the mean of the two middle values for an even count); NaN for no values.
double median(std::vector<double> values);

}  // namespace aam25d
