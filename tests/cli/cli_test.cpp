// End-to-end tests of the `catmull` command: exit codes, error messages, no
// output file left behind on error, the --frames timing line, AOV files,
// --path, --simd, --stats and `catmull info`.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "support/cli_run.h"
#include "support/npy_read.h"

namespace fs = std::filesystem;

namespace {

using catmull::test::RunResult;

class CliTest : public ::testing::Test {
 protected:
  RunResult run(const std::string& args) {
    return catmull::test::run_shell(std::string(CATMULL_CLI_PATH) + " " + args);
  }

  std::string path(const std::string& name) const { return scratch_.file(name); }

  void write(const std::string& name, const std::string& bytes) {
    std::ofstream(path(name), std::ios::binary) << bytes;
  }

  // Nothing but the inputs the test wrote is left in the directory.
  void expect_no_outputs(const std::vector<std::string>& inputs = {}) {
    for (const auto& e : fs::directory_iterator(scratch_.path())) {
      const std::string name = e.path().filename().string();
      EXPECT_NE(std::find(inputs.begin(), inputs.end(), name), inputs.end())
          << "left behind: " << name;
    }
  }

  catmull::test::ScratchDir scratch_{"catmull_cli"};
};

const char* kTrianglePly =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
    "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";

// kTrianglePly with its one face line replaced.
std::string replace_face(std::string ply, const std::string& face) {
  const size_t at = ply.find("3 0 1 2");
  return ply.replace(at, 7, face);
}

// "catmull: tris=T frames=N median_ms=X min_ms=Y\n", exactly.
bool is_timing_line(const std::string& s, int frames) {
  int tris = 0, n = 0, used = 0;
  double median = 0, min = 0;
  if (std::sscanf(s.c_str(), "catmull: tris=%d frames=%d median_ms=%lf min_ms=%lf%n", &tris, &n,
                  &median, &min, &used) != 4)
    return false;
  return n == frames && median >= min && min > 0 && s.substr(size_t(used)) == "\n" &&
         s.find("median_ms=") != std::string::npos;
}

TEST_F(CliTest, RendersBuiltInSceneToPng) {
  const RunResult r = run("render --resolution 64,36 --output " + path("out.png"));
  EXPECT_EQ(r.exit_code, 0) << r.out;
  ASSERT_TRUE(fs::exists(path("out.png")));
  std::ifstream f(path("out.png"), std::ios::binary);
  char magic[8] = {};
  f.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
}

TEST_F(CliTest, UnknownFlagIsUsageError) {
  const RunResult r = run("render --no-such-flag --output " + path("out.png"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.out.find("catmull: error:"), std::string::npos) << r.out;
  expect_no_outputs();
}

TEST_F(CliTest, MissingSubcommandIsUsageError) {
  EXPECT_EQ(run("").exit_code, 2);
}

TEST_F(CliTest, BadResolutionsAreRefused) {
  for (const char* res : {"0,10", "10,0", "-5,10", "10", "a,b", "1.5,3"}) {
    const RunResult r = run(std::string("render --resolution ") + res + " --output " + path("out.png"));
    EXPECT_EQ(r.exit_code, 2) << res << ": " << r.out;
    EXPECT_NE(r.out.find("catmull: error:"), std::string::npos) << r.out;
  }
  expect_no_outputs();
}

TEST_F(CliTest, AbsurdResolutionIsRefusedBeforeAllocating) {
  // 10^10 pixels would need hundreds of GiB: the refusal must come first
  // (a ctest timeout or an OOM kill would show it did not).
  const RunResult r = run("render --resolution 100000,100000 --output " + path("out.png"));
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("too large"), std::string::npos) << r.out;
  expect_no_outputs();
}

TEST_F(CliTest, ZeroFieldOfViewAndNearAreRefused) {
  EXPECT_EQ(run("render --camera-view-angle 0 --output " + path("a.png")).exit_code, 2);
  EXPECT_EQ(run("render --near 0 --output " + path("b.png")).exit_code, 2);
  EXPECT_EQ(run("render --near -1 --output " + path("c.png")).exit_code, 2);
  EXPECT_EQ(run("render --near 10 --far 5 --output " + path("d.png")).exit_code, 2);
  expect_no_outputs();
}

TEST_F(CliTest, MissingModelIsInputError) {
  const RunResult r = run("render " + path("nope.ply") + " --output " + path("out.png"));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("nope.ply"), std::string::npos) << r.out;
  expect_no_outputs();
}

TEST_F(CliTest, BrokenPlyFilesAreInputErrors) {
  const std::string good = kTrianglePly;
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"empty.ply", ""},
      {"garbage.ply", "\x7f\x45\x4c\x46 this is not a ply file at all"},
      {"truncated.ply", good.substr(0, good.size() - 12)},
      {"header_only.ply", good.substr(0, good.find("end_header"))},
      {"out_of_range.ply", replace_face(good, "3 0 1 7")},
      {"negative.ply", replace_face(good, "3 0 -1 2")},
  };
  std::vector<std::string> inputs;
  for (const auto& [name, bytes] : cases) {
    write(name, bytes);
    inputs.push_back(name);
  }
  for (const auto& [name, bytes] : cases) {
    const RunResult r = run("render " + path(name) + " --output " + path("out.png"));
    EXPECT_EQ(r.exit_code, 1) << name << ": " << r.out;
    EXPECT_NE(r.out.find("catmull: error:"), std::string::npos) << name << ": " << r.out;
    EXPECT_NE(r.out.find(name), std::string::npos) << "message should name the file: " << r.out;
  }
  expect_no_outputs(inputs);
}

TEST_F(CliTest, NonFinitePositionsAreDroppedWithOneWarning) {
  write("nan.ply",
        "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
        "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0\n1 0 0\n0 1 0\nnan 1 0\n3 0 1 2\n3 1 3 2\n");
  const RunResult r = run("render " + path("nan.ply") + " --resolution 32,32 --output " + path("out.png"));
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("catmull: warning: dropped 1 triangles with NaN"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(path("out.png")));
}

TEST_F(CliTest, UnwritableOutputIsInputErrorAndLeavesNoFile) {
  const RunResult r = run("render --resolution 16,16 --output " + path("no/such/dir/out.png"));
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("out.png"), std::string::npos) << r.out;
  expect_no_outputs();
}

TEST_F(CliTest, BadAovSpecsAreUsageErrors) {
  EXPECT_EQ(run("render --aov color=" + path("a.npy") + " --output " + path("o.png")).exit_code, 2);
  EXPECT_EQ(run("render --aov depth --output " + path("o.png")).exit_code, 2);
  EXPECT_EQ(run("render --aov depth=" + path("a.txt") + " --output " + path("o.png")).exit_code, 2);
  expect_no_outputs();
}

TEST_F(CliTest, FramesPrintsExactlyOneTimingLine) {
  const RunResult r = run("render --resolution 64,36 --frames 3 --output " + path("out.png"));
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_TRUE(is_timing_line(r.out, 3)) << r.out;
}

TEST_F(CliTest, WritesEveryAovAsNpy) {
  const RunResult r = run("render --resolution 40,30 --output " + path("out.png") +
                          " --aov depth=" + path("d.npy") + " --aov id=" + path("i.npy") +
                          " --aov bary=" + path("b.npy") + " --aov normal=" + path("n.npy") +
                          " --aov overdraw=" + path("o.npy"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  struct Expect {
    const char* file;
    const char* dtype;
    std::vector<size_t> shape;
  };
  for (const Expect& e : {Expect{"d.npy", "<f4", {30, 40}}, Expect{"i.npy", "<u4", {30, 40}},
                          Expect{"b.npy", "<f4", {30, 40, 2}}, Expect{"n.npy", "<f4", {30, 40, 3}},
                          Expect{"o.npy", "<u4", {30, 40}}}) {
    catmull::test::NpyArray a;
    ASSERT_TRUE(catmull::test::read_npy(path(e.file), a)) << e.file;
    EXPECT_EQ(a.dtype, e.dtype) << e.file;
    EXPECT_EQ(a.shape, e.shape) << e.file;
  }
  // The built-in scene's floor reaches the bottom row: ids there are valid,
  // and the top-left corner is sky.
  catmull::test::NpyArray ids, depth;
  ASSERT_TRUE(catmull::test::read_npy(path("i.npy"), ids));
  ASSERT_TRUE(catmull::test::read_npy(path("d.npy"), depth));
  EXPECT_EQ(ids.u32()[0], 0xFFFFFFFFu);
  EXPECT_EQ(depth.f32()[0], 0.0f);
  EXPECT_NE(ids.u32()[29 * 40 + 20], 0xFFFFFFFFu);
  EXPECT_GT(depth.f32()[29 * 40 + 20], 0.0f);
}

TEST_F(CliTest, RendersAPlyModel) {
  write("tri.ply", kTrianglePly);
  const RunResult r = run("render " + path("tri.ply") + " --resolution 32,32 --shading unlit --output " +
                          path("out.png") + " --aov id=" + path("id.npy"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  catmull::test::NpyArray ids;
  ASSERT_TRUE(catmull::test::read_npy(path("id.npy"), ids));
  size_t covered = 0;
  for (size_t i = 0; i < 32 * 32; ++i) covered += ids.u32()[i] == 0;
  EXPECT_GT(covered, 100u);  // framed to fill much of the image
}

// The whole file, or "" when it cannot be read.
std::string slurp(const std::string& file) {
  std::ifstream f(file, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

// The lines of `text`, without their '\n'.
std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) out.push_back(line);
  return out;
}

// `catmull info`: the SIMD targets, best first, one per line.
TEST_F(CliTest, InfoListsSimdTargetsOnePerLine) {
  const RunResult r = run("info");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const std::vector<std::string> targets = lines_of(r.out);
  ASSERT_FALSE(targets.empty()) << r.out;
  for (const std::string& t : targets) {
    EXPECT_FALSE(t.empty()) << r.out;
    EXPECT_EQ(t.find_first_of(" \t:"), std::string::npos) << "not a bare name: '" << t << "'";
  }
}

TEST_F(CliTest, UnknownSimdTargetIsUsageErrorListingTheValidOnes) {
  const RunResult info = run("info");
  ASSERT_EQ(info.exit_code, 0) << info.out;
  const RunResult r = run("render --simd NOPE --resolution 16,16 --output " + path("out.png") +
                          " --aov depth=" + path("d.npy"));
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("catmull: error:"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("--simd"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("NOPE"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("best"), std::string::npos) << r.out;
  for (const std::string& t : lines_of(info.out)) EXPECT_NE(r.out.find(t), std::string::npos) << t << ": " << r.out;
  EXPECT_EQ(run("render --simd --output " + path("out.png")).exit_code, 2);  // no value
  expect_no_outputs();
}

TEST_F(CliTest, UnknownPathIsUsageError) {
  const RunResult r = run("render --path slow --resolution 16,16 --output " + path("out.png"));
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("--path"), std::string::npos) << r.out;
  expect_no_outputs();
}

// The two paths write the same files, byte for byte: the PNG and every AOV.
TEST_F(CliTest, FastAndReferencePathsWriteIdenticalFiles) {
  const std::vector<std::string> aovs = {"depth", "id", "bary", "normal", "overdraw"};
  for (const std::string p : {"fast", "reference"}) {
    std::string args = "render --resolution 96,54 --path " + p + " --output " + path(p + ".png");
    for (const std::string& a : aovs) args += " --aov " + a + "=" + path(p + "_" + a + ".npy");
    const RunResult r = run(args);
    ASSERT_EQ(r.exit_code, 0) << p << ": " << r.out;
  }
  const std::string png = slurp(path("fast.png"));
  ASSERT_GT(png.size(), 8u);
  EXPECT_TRUE(png == slurp(path("reference.png"))) << "PNGs differ";
  for (const std::string& a : aovs) {
    const std::string fast = slurp(path("fast_" + a + ".npy"));
    ASSERT_GT(fast.size(), 128u) << a;
    EXPECT_TRUE(fast == slurp(path("reference_" + a + ".npy"))) << a << ".npy differs";
  }
}

// Every SIMD target the CPU supports, by the name `info` prints (and in
// lower case), renders the same PNG as the best one.
TEST_F(CliTest, EverySimdTargetWritesTheSamePng) {
  const RunResult info = run("info");
  ASSERT_EQ(info.exit_code, 0) << info.out;
  const RunResult best = run("render --resolution 64,36 --output " + path("best.png"));
  ASSERT_EQ(best.exit_code, 0) << best.out;
  const std::string expected = slurp(path("best.png"));
  ASSERT_GT(expected.size(), 8u);
  for (std::string t : lines_of(info.out)) {
    std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    const RunResult r = run("render --resolution 64,36 --simd " + t + " --output " + path(t + ".png"));
    ASSERT_EQ(r.exit_code, 0) << t << ": " << r.out;
    EXPECT_TRUE(slurp(path(t + ".png")) == expected) << t << ": PNG differs from the best target's";
  }
}

// --stats: one line naming the path and the SIMD target that rendered.
TEST_F(CliTest, StatsNamePathAndSimdTarget) {
  const RunResult info = run("info");
  ASSERT_EQ(info.exit_code, 0) << info.out;
  const std::vector<std::string> targets = lines_of(info.out);
  ASSERT_FALSE(targets.empty());
  const RunResult best = run("render --resolution 32,18 --stats --output " + path("a.png"));
  ASSERT_EQ(best.exit_code, 0) << best.out;
  EXPECT_NE(best.out.find("catmull: stats path=fast simd=" + targets.front() + " "), std::string::npos)
      << best.out;
  EXPECT_NE(best.out.find(" triangles_in="), std::string::npos) << best.out;
  const RunResult last = run("render --resolution 32,18 --stats --path reference --simd " + targets.back() +
                             " --output " + path("b.png"));
  ASSERT_EQ(last.exit_code, 0) << last.out;
  EXPECT_NE(last.out.find("catmull: stats path=reference simd=" + targets.back() + " "), std::string::npos)
      << last.out;
  // The scanline rasterizer always runs on the reference path.
  const RunResult scan = run("render --resolution 32,18 --stats --raster scanline --output " + path("c.png"));
  ASSERT_EQ(scan.exit_code, 0) << scan.out;
  EXPECT_NE(scan.out.find("path=reference"), std::string::npos) << scan.out;
  // Without --stats, nothing on stdout (FramesPrintsExactlyOneTimingLine
  // checks the --frames line alone).
  const RunResult quiet = run("render --resolution 32,18 --output " + path("d.png"));
  EXPECT_EQ(quiet.out, "") << quiet.out;
}

// ---- MSAA / SSAA (issue 5) ------------------------------------------------------

// The number after `key` in a --stats line, or -1.
long long stat_value(const std::string& out, const std::string& key) {
  const size_t at = out.find(" " + key + "=");
  if (at == std::string::npos) return -1;
  return std::atoll(out.c_str() + at + key.size() + 2);
}

// Sample counts other than 1, 2, 4, 8 and 16 are usage errors that name the
// flag, before any file is written.
TEST_F(CliTest, BadSampleCountsAreUsageErrors) {
  for (const std::string args : {"--msaa 3", "--msaa 0", "--msaa 32", "--msaa x", "--ssaa 0", "--ssaa 5"}) {
    const RunResult r = run("render --resolution 32,18 " + args + " --output " + path("out.png"));
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find("catmull: error:"), std::string::npos) << args << ": " << r.out;
    EXPECT_NE(r.out.find(args.substr(0, 6)), std::string::npos) << args << ": the message names the flag: " << r.out;
  }
  expect_no_outputs();
}

// MSAA and SSAA together are refused.
TEST_F(CliTest, MsaaWithSsaaIsUsageError) {
  for (const std::string args : {"--msaa 4 --ssaa 4", "--ssaa 2 --msaa 8"}) {
    const RunResult r = run("render --resolution 32,18 " + args + " --output " + path("out.png"));
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find("catmull: error:"), std::string::npos) << args << ": " << r.out;
    EXPECT_NE(r.out.find("--msaa"), std::string::npos) << args << ": " << r.out;
    EXPECT_NE(r.out.find("--ssaa"), std::string::npos) << args << ": " << r.out;
  }
  expect_no_outputs();
  // One of them at 1 is no conflict.
  const RunResult ok = run("render --resolution 32,18 --msaa 1 --ssaa 4 --output " + path("ok.png"));
  EXPECT_EQ(ok.exit_code, 0) << ok.out;
}

// --stats reports the sample count and the shader invocations: under 4x
// MSAA one run per pixel per triangle (at least the 1x count; more where
// edges cross pixels: about twice as many at 96x54, where the teapot's
// triangles are about a pixel each), under 4x SSAA
// about four times the 1x count, and never fewer than under MSAA (the same
// samples pass the depth test).
TEST_F(CliTest, StatsReportSamplesAndShaderInvocations) {
  const RunResult one = run("render --resolution 96,54 --stats --output " + path("one.png"));
  ASSERT_EQ(one.exit_code, 0) << one.out;
  EXPECT_EQ(stat_value(one.out, "samples"), 1) << one.out;
  const long long base = stat_value(one.out, "shader_invocations");
  ASSERT_GT(base, 1000) << one.out;
  const RunResult msaa = run("render --resolution 96,54 --msaa 4 --stats --output " + path("msaa.png"));
  ASSERT_EQ(msaa.exit_code, 0) << msaa.out;
  EXPECT_NE(msaa.out.find(" samples=4 "), std::string::npos) << msaa.out;
  EXPECT_NE(msaa.out.find(" shader_invocations="), std::string::npos) << msaa.out;
  const long long m = stat_value(msaa.out, "shader_invocations");
  EXPECT_GE(m, base) << msaa.out;
  const RunResult ssaa = run("render --resolution 96,54 --ssaa 4 --stats --output " + path("ssaa.png"));
  ASSERT_EQ(ssaa.exit_code, 0) << ssaa.out;
  EXPECT_NE(ssaa.out.find(" samples=4 "), std::string::npos) << ssaa.out;
  const long long s = stat_value(ssaa.out, "shader_invocations");
  // SSAA shades every depth-passing sample: about 4x the 1x run's
  // (whose own invocations are fewer: deferred shading skips the samples
  // covered again before their tile is shaded).
  const long long shaded = stat_value(one.out, "fragments_shaded");
  EXPECT_LE(base, shaded) << one.out;
  EXPECT_GT(s, shaded * 3) << ssaa.out;
  EXPECT_LT(s, shaded * 5) << ssaa.out;
  EXPECT_GT(s, m) << ssaa.out;
  // Anti-aliasing changes the picture.
  EXPECT_FALSE(slurp(path("one.png")) == slurp(path("msaa.png")));
}

}  // namespace
