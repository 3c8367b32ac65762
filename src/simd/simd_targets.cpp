// Choosing the SIMD target of the Highway kernels (catmull/simd.h).
#include "catmull/simd.h"

#include <hwy/highway.h>
#include <hwy/targets.h>

namespace catmull {

namespace {

int64_t forced_target = 0;  // 0: the best

// Every target this CPU supports among those compiled (HWY_TARGETS is the
// same in every kernel file: HWY_COMPILE_ALL_ATTAINABLE is set for the whole
// library), best first. Asked once, with the test mock off, so that it lists
// all; later calls never touch the dispatch (a render may be running).
const std::vector<int64_t>& all_targets() {
  static const std::vector<int64_t> targets = [] {
    hwy::SetSupportedTargetsForTest(0);
    std::vector<int64_t> out;
    const int64_t supported = hwy::SupportedTargets() & HWY_TARGETS;
    for (int64_t bits = supported; bits != 0; bits &= bits - 1) out.push_back(bits & ~(bits - 1));
    if (forced_target != 0) hwy::SetSupportedTargetsForTest(forced_target);
    return out;  // lowest bit first: Highway numbers better targets lower
  }();
  return targets;
}

}  // namespace

std::vector<std::string> simd_targets() {
  std::vector<std::string> names;
  for (int64_t t : all_targets()) names.emplace_back(hwy::TargetName(t));
  return names;
}

std::string simd_target() {
  if (forced_target != 0) return hwy::TargetName(forced_target);
  const std::vector<int64_t>& t = all_targets();
  return t.empty() ? std::string("none") : std::string(hwy::TargetName(t.front()));
}

bool set_simd_target(const std::string& name) {
  if (name.empty() || name == "best") {
    forced_target = 0;
    hwy::SetSupportedTargetsForTest(0);
    return true;
  }
  for (int64_t t : all_targets()) {
    if (name == hwy::TargetName(t)) {
      forced_target = t;
      hwy::SetSupportedTargetsForTest(t);
      return true;
    }
  }
  return false;
}

}  // namespace catmull
