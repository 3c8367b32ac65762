#include "args.h"

#include <algorithm>
#include <cstdlib>

#include "catmull/simd.h"

namespace catmull::bench {

bool parse_int(const std::string& s, int lo, int hi, int& out) {
  char* end = nullptr;
  const long v = std::strtol(s.c_str(), &end, 10);
  if (end == s.c_str() || *end != '\0' || v < lo || v > hi) return false;
  out = int(v);
  return true;
}

bool parse_path(const std::string& value, RenderPath& out) {
  if (value == "fast") {
    out = RenderPath::kFast;
  } else if (value == "reference") {
    out = RenderPath::kReference;
  } else {
    return false;
  }
  return true;
}

bool parse_simd(const std::string& value, std::string& out, std::string& problem) {
  const std::vector<std::string> targets = simd_targets();
  if (value != "best" && std::find(targets.begin(), targets.end(), value) == targets.end()) {
    std::string valid;
    for (const std::string& t : targets) valid += t + ", ";
    problem = "--simd: unknown target " + value + " (valid: " + valid + "best)";
    return false;
  }
  out = value;
  return true;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace catmull::bench
