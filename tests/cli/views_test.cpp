// End-to-end tests of many views through the `catmull` command: --views
// files (numbering, errors with file:line, nothing written on a bad file),
// --turntable (view 0 is the plain render, view i the azimuth 360 i / N),
// output patterns, the progress bar, AOVs as .exr, and --no-background.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#define STB_IMAGE_IMPLEMENTATION
#define STB_IMAGE_STATIC
#include <stb/stb_image.h>

#include "support/exr_read.h"
#include "support/cli_run.h"
#include "support/npy_read.h"
#include "views.h"

namespace fs = std::filesystem;

namespace {

using catmull::test::RunResult;

class ViewsTest : public ::testing::Test {
 protected:
  // Runs `command` through the shell, stdout and stderr together.
  static RunResult shell(const std::string& command) { return catmull::test::run_shell(command); }

  RunResult run(const std::string& args) { return shell(std::string(CATMULL_CLI_PATH) + " " + args); }

  std::string path(const std::string& name) const { return scratch_.file(name); }

  void write(const std::string& name, const std::string& bytes) {
    std::ofstream(path(name), std::ios::binary) << bytes;
  }

  std::string read(const std::string& name) const {
    std::ifstream f(path(name), std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  }

  // The names in the directory, sorted.
  std::vector<std::string> files() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(scratch_.path())) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

  catmull::test::ScratchDir scratch_{"catmull_views"};
};

const char* kTrianglePly =
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
    "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";

const char* kSmall = "--resolution 48,27 ";

TEST_F(ViewsTest, ViewsFileWritesNumberedOutputs) {
  write("views.txt",
        "# three cameras; blank lines and comments are skipped\n"
        "{\"position\":[0,2,8],\"focal_point\":[0,0,0],\"view_up\":[0,1,0],\"view_angle\":30}\n"
        "\n"
        "   # an indented comment\r\n"
        "{ \"azimuth\" : 45 , \"elevation\" : 20 }\r\n"
        "{\"intrinsics\":[40,40,23.5,13.5],\"extrinsics\":[1,0,0,0, 0,-1,0,0, 0,0,-1,8]}");
  const RunResult r = run(std::string("render ") + kSmall + "--views " + path("views.txt") +
                          " --output " + path("out_%04d.png") + " --aov depth=" + path("d_%d.npy") +
                          " --aov id=" + path("id_%02d.exr") + " --camera-out " + path("cam_%d.json"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out, "");  // no progress bar: stderr is a pipe here
  EXPECT_EQ(files(), (std::vector<std::string>{"cam_0.json", "cam_1.json", "cam_2.json", "d_0.npy",
                                               "d_1.npy", "d_2.npy", "id_00.exr", "id_01.exr",
                                               "id_02.exr", "out_0000.png", "out_0001.png",
                                               "out_0002.png", "views.txt"}));
  // Three different cameras.
  EXPECT_NE(read("cam_0.json"), read("cam_1.json"));
  EXPECT_NE(read("cam_1.json"), read("cam_2.json"));

  // Each view is the render of the same camera flags on their own.
  const RunResult first = run(std::string("render ") + kSmall +
                              "--camera-position 0,2,8 --camera-focal-point 0,0,0 --camera-view-up 0,1,0 "
                              "--camera-view-angle 30 --output " + path("first.png"));
  ASSERT_EQ(first.exit_code, 0) << first.out;
  EXPECT_EQ(read("first.png"), read("out_0000.png"));
  const RunResult second = run(std::string("render ") + kSmall +
                               "--camera-azimuth-angle 45 --camera-elevation-angle 20 --output " +
                               path("second.png"));
  ASSERT_EQ(second.exit_code, 0) << second.out;
  EXPECT_EQ(read("second.png"), read("out_0001.png"));
  const RunResult third = run(std::string("render ") + kSmall +
                              "--camera-intrinsics 40,40,23.5,13.5 --camera-extrinsics "
                              "1,0,0,0,0,-1,0,0,0,0,-1,8 --output " + path("third.png"));
  ASSERT_EQ(third.exit_code, 0) << third.out;
  EXPECT_EQ(read("third.png"), read("out_0002.png"));
}

TEST_F(ViewsTest, TurntableViewZeroIsThePlainRenderAndViewIIsItsAzimuth) {
  const RunResult r =
      run(std::string("render ") + kSmall + "--turntable 4 --output " + path("t_%d.png") + " --aov depth=" +
          path("t_%d.exr"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(files(), (std::vector<std::string>{"t_0.exr", "t_0.png", "t_1.exr", "t_1.png", "t_2.exr",
                                               "t_2.png", "t_3.exr", "t_3.png"}));
  ASSERT_EQ(run(std::string("render ") + kSmall + "--output " + path("plain.png")).exit_code, 0);
  EXPECT_EQ(read("plain.png"), read("t_0.png"));
  ASSERT_EQ(run(std::string("render ") + kSmall + "--camera-azimuth-angle 90 --output " + path("az90.png"))
                .exit_code,
            0);
  EXPECT_EQ(read("az90.png"), read("t_1.png"));
  EXPECT_NE(read("t_0.png"), read("t_1.png"));
  EXPECT_NE(read("t_1.png"), read("t_2.png"));
}

TEST_F(ViewsTest, TurntableDefaultOutputIsNumbered) {
  const std::string cli = CATMULL_CLI_PATH;
  const RunResult r = shell("cd " + scratch_.path().string() + " && " + cli + " render " + kSmall + "--turntable 2");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(files(), (std::vector<std::string>{"render_0000.png", "render_0001.png"}));
}

TEST_F(ViewsTest, BadViewsLinesNameFileAndLineAndWriteNothing) {
  const std::string good = "{\"azimuth\":10}\n# comment\n";  // the bad line is line 3
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"garbage", "this is not json"},
      {"short array", "{\"position\":[0,1]}"},
      {"long array", "{\"intrinsics\":[1,2,3,4,5]}"},
      {"huge array", [] {
         std::string s = "{\"extrinsics\":[1";
         for (int i = 0; i < 100000; ++i) s += ",1";
         return s + "]}";
       }()},
      {"unknown key", "{\"positon\":[0,1,5]}"},
      {"repeated key", "{\"azimuth\":1,\"azimuth\":2}"},
      {"number for an array", "{\"view_up\":1}"},
      {"array for a number", "{\"view_angle\":[30]}"},
      {"trailing comma", "{\"azimuth\":10,}"},
      {"not closed", "{\"azimuth\":10"},
      {"text after", "{\"azimuth\":10} x"},
      {"bad number", "{\"azimuth\":01}"},
      {"hex number", "{\"azimuth\":0x10}"},
      {"nan", "{\"azimuth\":NaN}"},
      {"out of range", "{\"azimuth\":1e39}"},
      {"string value", "{\"azimuth\":\"10\"}"},
      {"nested", "{\"position\":[[0],1,2]}"},
      {"zero view angle", "{\"view_angle\":0}"},
      {"zero focal length", "{\"intrinsics\":[0,1,2,3]}"},
      {"negative near", "{\"near\":-1}"},
      {"pose twice", "{\"position\":[0,0,5],\"extrinsics\":[1,0,0,0,0,1,0,0,0,0,1,0]}"},
      {"unusable camera", "{\"position\":[0,0,5],\"focal_point\":[0,0,5]}"},
      {"escaped key", "{\"azi\\u006duth\":1}"},
      {"nul byte", std::string("{\"azimuth\"\0:1}", 14)},
      {"array", "[1,2,3]"},
  };
  for (const auto& [name, line] : cases) {
    SCOPED_TRACE(name);
    write("views.txt", good + line + "\n{\"azimuth\":20}\n");
    const RunResult r = run(std::string("render ") + kSmall + "--views " + path("views.txt") + " --output " +
                            path("o_%d.png") + " --aov depth=" + path("d_%d.npy"));
    EXPECT_EQ(r.exit_code, 1) << r.out;
    EXPECT_NE(r.out.find("catmull: error: " + path("views.txt") + ":3: "), std::string::npos) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << "one line: " << r.out;
    EXPECT_EQ(files(), std::vector<std::string>{"views.txt"});
  }
}

TEST_F(ViewsTest, UnreadableOrEmptyViewsFilesAreInputErrors) {
  for (const std::string& content : {std::string(""), std::string("# only a comment\n\n   \n")}) {
    write("views.txt", content);
    const RunResult r = run("render --views " + path("views.txt") + " --output " + path("o_%d.png"));
    EXPECT_EQ(r.exit_code, 1) << r.out;
    EXPECT_NE(r.out.find("no views"), std::string::npos) << r.out;
  }
  const RunResult missing = run("render --views " + path("nope.txt") + " --output " + path("o_%d.png"));
  EXPECT_EQ(missing.exit_code, 1) << missing.out;
  EXPECT_NE(missing.out.find("nope.txt"), std::string::npos) << missing.out;
  EXPECT_EQ(files(), std::vector<std::string>{"views.txt"});
}

TEST_F(ViewsTest, BadPatternsAreUsageErrors) {
  const std::string views = path("views.txt");
  write("views.txt", "{}\n");
  const std::vector<std::string> cases = {
      "--turntable 3 --output " + path("plain.png"),
      "--turntable 3 --output " + path("x%s.png"),
      "--turntable 3 --output " + path("x%n.png"),
      "--turntable 3 --output " + path("x%x.png"),
      "--turntable 3 --output " + path("x%ld.png"),
      "--turntable 3 --output " + path("x%-4d.png"),
      "--turntable 3 --output " + path("x%100d.png"),
      "--turntable 3 --output " + path("x%00d.png"),
      "--turntable 3 --output " + path("x%d_%d.png"),
      "--turntable 3 --output " + path("x%"),
      "--turntable 3 --output " + path("x%%.png"),
      "--turntable 3 --output " + path("x%d.png") + " --aov depth=" + path("d.npy"),
      "--turntable 3 --output " + path("x%d.png") + " --camera-out " + path("c.json"),
      "--views " + views + " --output " + path("x.png"),
      "--views " + views + " --turntable 3 --output " + path("x%d.png"),
      "--turntable 0 --output " + path("x%d.png"),
      "--turntable 3 --frames 2 --output " + path("x%d.png"),
      "--turntable 3 --ndc --output " + path("x%d.png"),
  };
  for (const std::string& args : cases) {
    const RunResult r = run("render " + args);
    EXPECT_EQ(r.exit_code, 2) << args << ": " << r.out;
    EXPECT_NE(r.out.find("catmull: error:"), std::string::npos) << r.out;
  }
  EXPECT_EQ(files(), std::vector<std::string>{"views.txt"});
}

TEST_F(ViewsTest, PercentPercentIsALiteralPercent) {
  const RunResult r = run(std::string("render ") + kSmall + "--turntable 2 --output " + path("a%%_%03d.png"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(files(), (std::vector<std::string>{"a%_000.png", "a%_001.png"}));
}

TEST_F(ViewsTest, ProgressBarOnlyOnATerminal) {
  const std::string args = std::string("render ") + kSmall + "--turntable 3 --output " + path("p_%d.png");
  const RunResult piped = run(args);
  ASSERT_EQ(piped.exit_code, 0) << piped.out;
  EXPECT_EQ(piped.out, "");
  // util-linux's script(1) runs the command on a pseudo-terminal.
  if (::access("/usr/bin/script", X_OK) != 0) GTEST_SKIP() << "no /usr/bin/script";
  const RunResult tty = shell("/usr/bin/script -qec '" + std::string(CATMULL_CLI_PATH) + " " + args + "' /dev/null");
  ASSERT_EQ(tty.exit_code, 0) << tty.out;
  // 20 characters between the brackets: 1/3 fills 6 of them.
  const std::string one = "\r[" + std::string(6, '#') + std::string(14, '.') + "] 1/3 views";
  const std::string all = "\r[" + std::string(20, '#') + "] 3/3 views";
  EXPECT_NE(tty.out.find(one), std::string::npos) << tty.out;
  EXPECT_NE(tty.out.find(all), std::string::npos) << tty.out;
}

TEST_F(ViewsTest, AovsAsExrHoldTheNpyValues) {
  std::string args = std::string("render ") + kSmall + "--output " + path("o.png");
  for (const char* aov : {"depth", "id", "bary", "normal", "overdraw"}) {
    args += std::string(" --aov ") + aov + "=" + path(std::string(aov) + ".npy");
    args += std::string(" --aov ") + aov + "=" + path(std::string(aov) + (aov[0] == 'n' ? ".EXR" : ".exr"));
  }
  const RunResult r = run(args);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  struct Expect {
    const char* aov;
    const char* ext;
    std::vector<std::string> names;  // interleaved channel order
    int pixel_type;
  };
  for (const Expect& e : {Expect{"depth", ".exr", {"Y"}, TINYEXR_PIXELTYPE_FLOAT},
                          Expect{"id", ".exr", {"Y"}, TINYEXR_PIXELTYPE_UINT},
                          Expect{"bary", ".exr", {"R", "G"}, TINYEXR_PIXELTYPE_FLOAT},
                          Expect{"normal", ".EXR", {"R", "G", "B"}, TINYEXR_PIXELTYPE_FLOAT},
                          Expect{"overdraw", ".exr", {"Y"}, TINYEXR_PIXELTYPE_UINT}}) {
    SCOPED_TRACE(e.aov);
    catmull::test::NpyArray npy;
    ASSERT_TRUE(catmull::test::read_npy(path(std::string(e.aov) + ".npy"), npy));
    catmull::test::ExrImage exr;
    std::string error;
    ASSERT_TRUE(catmull::test::read_exr(path(std::string(e.aov) + e.ext), exr, error)) << error;
    EXPECT_EQ(exr.width, 48);
    EXPECT_EQ(exr.height, 27);
    ASSERT_EQ(exr.names.size(), e.names.size());
    const auto* words = reinterpret_cast<const uint32_t*>(npy.bytes.data());
    const size_t channels = e.names.size();
    for (size_t c = 0; c < channels; ++c) {
      const auto* plane = catmull::test::exr_channel(exr, e.names[c]);
      ASSERT_NE(plane, nullptr) << e.names[c];
      for (size_t p = 0; p < 48 * 27; ++p) ASSERT_EQ((*plane)[p], words[p * channels + c]) << e.names[c] << p;
    }
    for (int t : exr.pixel_types) EXPECT_EQ(t, e.pixel_type);
  }
}

TEST_F(ViewsTest, NoBackgroundGivesZeroAlphaOnEmptyPixelsOnly) {
  write("tri.ply", kTrianglePly);
  const RunResult r = run("render " + path("tri.ply") + " --resolution 32,32 --no-background --output " +
                          path("out.png") + " --aov id=" + path("id.npy"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  int w = 0, h = 0, n = 0;
  stbi_uc* rgba = stbi_load(path("out.png").c_str(), &w, &h, &n, 4);
  ASSERT_NE(rgba, nullptr) << stbi_failure_reason();
  ASSERT_EQ(w, 32);
  ASSERT_EQ(h, 32);
  EXPECT_EQ(n, 4);  // the PNG itself has an alpha channel
  catmull::test::NpyArray ids;
  ASSERT_TRUE(catmull::test::read_npy(path("id.npy"), ids));
  size_t empty = 0, covered = 0;
  for (size_t p = 0; p < 32 * 32; ++p) {
    const stbi_uc alpha = rgba[4 * p + 3];
    if (ids.u32()[p] == 0xFFFFFFFFu) {
      ++empty;
      EXPECT_EQ(alpha, 0) << p;
    } else {
      ++covered;
      EXPECT_EQ(alpha, 255) << p;
    }
  }
  stbi_image_free(rgba);
  EXPECT_GT(empty, 100u);
  EXPECT_GT(covered, 100u);
}

TEST(ViewLineTest, ParsesEveryKey) {
  auto v = catmull::cli::parse_view_line(
      " {\"position\": [1, -2.5, 3e1], \"focal_point\":[0,0,0],\"view_up\":[0,1,0],\"view_angle\":45,"
      "\"azimuth\":-10.5,\"elevation\":2E+1,\"near\":0.5,\"far\":1000}\t");
  ASSERT_TRUE(v) << v.error().message;
  EXPECT_EQ(*v.value().position, glm::vec3(1.0f, -2.5f, 30.0f));
  EXPECT_EQ(*v.value().view_up, glm::vec3(0.0f, 1.0f, 0.0f));
  EXPECT_EQ(*v.value().view_angle, 45.0f);
  EXPECT_EQ(*v.value().azimuth, -10.5f);
  EXPECT_EQ(*v.value().elevation, 20.0f);
  EXPECT_EQ(*v.value().near, 0.5f);
  EXPECT_EQ(*v.value().far, 1000.0f);
  EXPECT_FALSE(v.value().intrinsics);

  auto k = catmull::cli::parse_view_line(
      "{\"intrinsics\":[500,501,319.5,239.5],\"extrinsics\":[1,2,3,4,5,6,7,8,9,10,11,12]}");
  ASSERT_TRUE(k) << k.error().message;
  EXPECT_EQ(*k.value().intrinsics, glm::vec4(500.0f, 501.0f, 319.5f, 239.5f));
  const catmull::OpencvPose& pose = *k.value().extrinsics;
  EXPECT_EQ(pose.r[1][0], 2.0f);  // R(0, 1): glm is column-major
  EXPECT_EQ(pose.r[0][1], 5.0f);  // R(1, 0)
  EXPECT_EQ(pose.t, glm::vec3(4.0f, 8.0f, 12.0f));

  auto empty = catmull::cli::parse_view_line("{}");
  ASSERT_TRUE(empty) << empty.error().message;
  EXPECT_FALSE(empty.value().position);
}

// Random byte edits of valid lines: every result is a view or a one-line
// error, never a crash, a hang or a read out of bounds (the sanitizer build
// runs this too).
TEST(ViewLineTest, SurvivesMutatedLines) {
  const std::vector<std::string> seeds = {
      "{\"position\":[0,2,8],\"focal_point\":[0,0,0],\"view_up\":[0,1,0],\"view_angle\":30}",
      "{\"intrinsics\":[40,40,23.5,13.5],\"extrinsics\":[1,0,0,0,0,-1,0,0,0,0,-1,8]}",
      "{ \"azimuth\" : -4.5e-1 , \"elevation\" : 20, \"near\": 0.01, \"far\": 1E3 }",
  };
  std::mt19937 rng(12345);
  size_t parsed = 0;
  for (int iteration = 0; iteration < 30000; ++iteration) {
    std::string line = seeds[size_t(iteration) % seeds.size()];
    const int edits = 1 + int(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const size_t at = line.empty() ? 0 : rng() % line.size();
      static const char kBytes[] = "{}[],:\"-+.eE0123456789 \t\\\0\xff";
      const char byte = kBytes[rng() % (sizeof(kBytes) - 1)];
      switch (rng() % 3) {
        case 0: if (!line.empty()) line[at] = byte; break;
        case 1: line.insert(line.begin() + std::ptrdiff_t(at), byte); break;
        default: if (!line.empty()) line.erase(at, 1); break;
      }
    }
    const auto v = catmull::cli::parse_view_line(line);
    if (v) {
      ++parsed;
      continue;
    }
    const std::string& m = v.error().message;
    ASSERT_FALSE(m.empty()) << line;
    ASSERT_EQ(m.find('\n'), std::string::npos) << line;
    ASSERT_EQ(m.find('\0'), std::string::npos) << line;
  }
  EXPECT_GT(parsed, 0u);
}

TEST(FramePatternTest, FormatsTheViewNumber) {
  auto format = [](const std::string& text, int i) {
    auto p = catmull::cli::parse_frame_pattern(text);
    return p ? catmull::cli::format_frame(p.value(), i) : "refused: " + p.error().message;
  };
  EXPECT_EQ(format("out_%04d.png", 7), "out_0007.png");
  EXPECT_EQ(format("out_%04d.png", 123456), "out_123456.png");
  EXPECT_EQ(format("%d", 12), "12");
  EXPECT_EQ(format("%0d.exr", 3), "3.exr");
  EXPECT_EQ(format("v%3d", 5), "v  5");
  EXPECT_EQ(format("a%%b/%02d%%.npy", 1), "a%b/01%.npy");
  EXPECT_EQ(format("%099d", 1).size(), 99u);
  for (const char* bad : {"out.png", "%s", "%n", "%x", "%ld", "%-2d", "%+d", "% d", "%100d", "%00d",
                          "%d%d", "%d%", "%", "%%", "%*d", "%1$d", "%.2d"}) {
    EXPECT_FALSE(catmull::cli::parse_frame_pattern(bad)) << bad;
  }
}

}  // namespace
