// What the bench programs share to read their flags and time their frames
// (aa_bench, peer_bench, scale_bench): one spelling of each.
#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "catmull/options.h"

namespace catmull::bench {

// An integer in [lo, hi], the whole string.
bool parse_int(const std::string& s, int lo, int hi, int& out);

// --path: "fast" or "reference".
bool parse_path(const std::string& value, RenderPath& out);

// --simd: "best" or a target simd_targets() lists; else false, with the
// problem to print (the valid names).
bool parse_simd(const std::string& value, std::string& out, std::string& problem);

double median(std::vector<double> v);
double ms_since(std::chrono::steady_clock::time_point t0);

}  // namespace catmull::bench
