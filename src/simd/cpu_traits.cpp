#include "simd/cpu_traits.h"

#include <fstream>
#include <string>

namespace catmull::detail {

bool fast_gathers() {
  static const bool fast = [] {
#if defined(__x86_64__) && defined(__GNUC__)
    __builtin_cpu_init();
    if (!__builtin_cpu_is("intel")) return false;
    std::ifstream in("/sys/devices/system/cpu/vulnerabilities/gather_data_sampling");
    std::string state;
    if (!std::getline(in, state)) return false;
    return state.rfind("Mitigation", 0) != 0;
#else
    return false;
#endif
  }();
  return fast;
}

}  // namespace catmull::detail
