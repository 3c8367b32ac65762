// catmull/simd.h: which SIMD instruction set the fast path's kernels use.
// The kernels are compiled for several targets (Google Highway: SCALAR, the
// portable one-lane target, and on x86 SSSE3, SSE4, AVX2, AVX-512) and the
// best one the CPU supports is chosen at run time. Every target produces the
// same image, bit for bit; choosing one is for tests and benchmarks.
#pragma once

#include <string>
#include <vector>

namespace catmull {

// Targets compiled in and supported by this CPU, best first (e.g. "AVX3",
// "AVX2", "SSE4", "SSSE3", "SCALAR").
std::vector<std::string> simd_targets();

// The target the kernels run on now.
std::string simd_target();

// Restricts the kernels to `name` (one of simd_targets()); "" or "best"
// returns to the best target. Returns false, changing nothing, for an
// unknown or unsupported name. Process-wide: call it between renders, not
// during one. (simd_targets() and simd_target() only read; they may be
// called at any time.)
bool set_simd_target(const std::string& name);

}  // namespace catmull
