#include "common/landmarks.h"

namespace aam25d {

std::string schemeForCount(size_t count) {
  switch (count) {
    case 68: return "ibug68";
    case 58: return "imm58";
    default: return "custom" + std::to_string(count);
  }
}

}  // namespace aam25d
