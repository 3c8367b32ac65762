#include "views.h"

#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

namespace catmull::cli {

namespace {

// The most numbers an array value may hold (extrinsics: 12); a longer
// array is refused as soon as it is seen, whatever its length.
constexpr size_t kMaxArray = 12;

// What each key takes: a number (count 0) or an array of `count` numbers.
struct KeyInfo {
  const char* name;
  size_t count;
};
constexpr KeyInfo kKeys[] = {
    {"position", 3},  {"focal_point", 3}, {"view_up", 3}, {"view_angle", 0}, {"intrinsics", 4},
    {"extrinsics", 12}, {"azimuth", 0},   {"elevation", 0}, {"near", 0},     {"far", 0},
};
constexpr size_t kKeyCount = sizeof(kKeys) / sizeof(kKeys[0]);

// A key as it may appear in a message: at most 40 bytes, bytes outside
// printable ASCII as '?' (keys come from an untrusted file).
std::string printable(std::string_view key) {
  std::string s;
  for (size_t i = 0; i < key.size() && i < 40; ++i) {
    const unsigned char c = static_cast<unsigned char>(key[i]);
    s.push_back(c >= 0x20 && c < 0x7f ? char(c) : '?');
  }
  if (key.size() > 40) s += "...";
  return s;
}

// A recursive-descent parser for the one shape a view line has: an object
// of numbers and flat arrays of numbers. No recursion: arrays do not nest.
class LineParser {
 public:
  explicit LineParser(std::string_view text) : s_(text) {}

  Result<ViewSpec> parse() {
    ViewSpec view;
    bool seen[kKeyCount] = {};
    skip_space();
    if (!eat('{')) return fail("expected '{' (one JSON object per line)");
    skip_space();
    if (!eat('}')) {
      for (;;) {
        skip_space();
        std::string key;
        if (!read_key(key)) return fail(error_);
        size_t k = 0;
        while (k < kKeyCount && key != kKeys[k].name) ++k;
        if (k == kKeyCount)
          return make_error("unknown key \"" + printable(key) + "\" (keys: " + kViewKeys + ")");
        if (seen[k]) return make_error("key \"" + key + "\" given twice");
        seen[k] = true;
        skip_space();
        if (!eat(':')) return fail("expected ':' after \"" + key + "\"");
        skip_space();
        double numbers[kMaxArray];
        size_t n = 0;
        bool array = false;
        if (!read_value(key, numbers, n, array)) return fail(error_);
        if (kKeys[k].count == 0 && array) return make_error("\"" + key + "\" must be a number");
        if (kKeys[k].count > 0 && (!array || n != kKeys[k].count))
          return make_error("\"" + key + "\" must be an array of " + std::to_string(kKeys[k].count) +
                            " numbers" + (array ? ", not " + std::to_string(n) : ""));
        if (auto r = store(view, key, numbers); !r) return r.error();
        skip_space();
        if (eat('}')) break;
        if (!eat(',')) return fail("expected ',' or '}'");
      }
    }
    skip_space();
    if (i_ != s_.size()) return fail("unexpected text after the object");
    if (view.extrinsics && (view.position || view.focal_point || view.view_up))
      return make_error("\"extrinsics\" cannot be combined with position, focal_point or view_up");
    if (view.intrinsics && view.view_angle)
      return make_error("\"intrinsics\" cannot be combined with view_angle");
    return view;
  }

 private:
  // A syntax error, with the 1-based column it was found at.
  Error fail(const std::string& message) const {
    return make_error(message + " at column " + std::to_string(i_ + 1));
  }

  void skip_space() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\t' || s_[i_] == '\r')) ++i_;
  }

  bool eat(char c) {
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }

  // A JSON string without escapes (no key needs one).
  bool read_key(std::string& key) {
    if (!eat('"')) return set_error("expected a key in double quotes");
    const size_t start = i_;
    while (i_ < s_.size() && s_[i_] != '"') {
      const unsigned char c = static_cast<unsigned char>(s_[i_]);
      if (c == '\\') return set_error("escapes are not supported in keys");
      if (c < 0x20) return set_error("control character in a key");
      ++i_;
    }
    if (i_ == s_.size()) return set_error("unterminated key");
    key.assign(s_.substr(start, i_ - start));
    ++i_;
    return true;
  }

  // A number, or '[' numbers separated by ',' ']' (up to kMaxArray).
  bool read_value(const std::string& key, double* numbers, size_t& n, bool& array) {
    n = 0;
    array = eat('[');
    if (!array) {
      if (!read_number(key, numbers[0])) return false;
      n = 1;
      return true;
    }
    skip_space();
    if (eat(']')) return true;
    for (;;) {
      skip_space();
      if (n == kMaxArray) return set_error("\"" + key + "\" has too many numbers");
      if (!read_number(key, numbers[n])) return false;
      ++n;
      skip_space();
      if (eat(']')) return true;
      if (!eat(',')) return set_error("expected ',' or ']' in \"" + key + "\"");
    }
  }

  // JSON's number grammar exactly: -?(0|[1-9][0-9]*)(.[0-9]+)?([eE][+-]?[0-9]+)?,
  // converted by from_chars (locale-independent), finite as a float.
  bool read_number(const std::string& key, double& out) {
    auto digit = [&](size_t j) { return j < s_.size() && s_[j] >= '0' && s_[j] <= '9'; };
    const size_t start = i_;
    size_t j = i_;
    if (j < s_.size() && s_[j] == '-') ++j;
    if (!digit(j)) return set_error("expected a number in \"" + key + "\"");
    if (s_[j] == '0') {
      ++j;
    } else {
      while (digit(j)) ++j;
    }
    if (j < s_.size() && s_[j] == '.') {
      ++j;
      if (!digit(j)) return set_error("malformed number in \"" + key + "\"");
      while (digit(j)) ++j;
    }
    if (j < s_.size() && (s_[j] == 'e' || s_[j] == 'E')) {
      ++j;
      if (j < s_.size() && (s_[j] == '+' || s_[j] == '-')) ++j;
      if (!digit(j)) return set_error("malformed number in \"" + key + "\"");
      while (digit(j)) ++j;
    }
    const char* first = s_.data() + start;
    const char* last = s_.data() + j;
    const auto [end, ec] = std::from_chars(first, last, out);
    if (ec != std::errc() || end != last || !std::isfinite(float(out))) {
      return set_error("number " + printable(std::string_view(first, size_t(last - first))) + " in \"" +
                       key + "\" is out of range");
    }
    i_ = j;
    return true;
  }

  bool set_error(std::string message) {
    error_ = std::move(message);
    return false;
  }

  // Puts a checked value into its field; refuses values no camera can use.
  static Result<void> store(ViewSpec& view, const std::string& key, const double* v) {
    auto vec3 = [&] { return glm::vec3(float(v[0]), float(v[1]), float(v[2])); };
    const float x = float(v[0]);
    if (key == "position") {
      view.position = vec3();
    } else if (key == "focal_point") {
      view.focal_point = vec3();
    } else if (key == "view_up") {
      view.view_up = vec3();
    } else if (key == "view_angle") {
      if (!(x > 0.0f && x < 180.0f)) return make_error("\"view_angle\" must be in (0, 180) degrees");
      view.view_angle = x;
    } else if (key == "intrinsics") {
      if (!(v[0] > 0.0) || !(v[1] > 0.0)) return make_error("\"intrinsics\": fx and fy must be > 0");
      view.intrinsics = glm::vec4(float(v[0]), float(v[1]), float(v[2]), float(v[3]));
    } else if (key == "extrinsics") {
      std::array<float, 12> m;
      for (size_t k = 0; k < 12; ++k) m[k] = float(v[k]);
      view.extrinsics = pose_from_row_major(m);
    } else if (key == "azimuth") {
      view.azimuth = x;
    } else if (key == "elevation") {
      view.elevation = x;
    } else if (key == "near") {
      if (!(x > 0.0f)) return make_error("\"near\" must be > 0");
      view.near = x;
    } else if (key == "far") {
      if (!(x > 0.0f)) return make_error("\"far\" must be > 0");
      view.far = x;
    }
    return {};
  }

  std::string_view s_;
  size_t i_ = 0;
  std::string error_;
};

}  // namespace

OpencvPose pose_from_row_major(const std::array<float, 12>& v) {
  OpencvPose pose;
  for (int row = 0; row < 3; ++row) {
    for (int col = 0; col < 3; ++col) pose.r[col][row] = v[size_t(4 * row + col)];
    pose.t[row] = v[size_t(4 * row + 3)];
  }
  return pose;
}

Result<ViewSpec> parse_view_line(std::string_view text) { return LineParser(text).parse(); }

Result<std::vector<ViewSpec>> read_views_file(const std::string& path) {
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) return make_error(path + ": cannot read: " + std::strerror(errno));
  std::string text;
  char buf[1 << 16];
  size_t got;
  while ((got = std::fread(buf, 1, sizeof(buf), f.get())) > 0) text.append(buf, got);
  if (std::ferror(f.get())) return make_error(path + ": cannot read: " + std::strerror(errno));

  std::vector<ViewSpec> views;
  size_t start = 0;
  if (text.compare(0, 3, "\xEF\xBB\xBF") == 0) start = 3;  // a UTF-8 byte order mark
  for (size_t line = 1; start <= text.size(); ++line) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string_view s(text.data() + start, end - start);
    start = end + 1;
    size_t first = 0;
    while (first < s.size() && (s[first] == ' ' || s[first] == '\t' || s[first] == '\r')) ++first;
    if (first == s.size() || s[first] == '#') continue;
    auto view = parse_view_line(s);
    if (!view) return make_error(path + ":" + std::to_string(line) + ": " + view.error().message);
    view.value().line = line;
    views.push_back(view.value());
  }
  if (views.empty()) return make_error(path + ": no views (one JSON object per line)");
  return views;
}

Result<FramePattern> parse_frame_pattern(const std::string& text) {
  FramePattern p;
  bool found = false;
  for (size_t i = 0; i < text.size(); ++i) {
    std::string& part = found ? p.suffix : p.prefix;
    if (text[i] != '%') {
      part.push_back(text[i]);
      continue;
    }
    if (i + 1 < text.size() && text[i + 1] == '%') {
      part.push_back('%');
      ++i;
      continue;
    }
    if (found) return make_error("'" + text + "' has more than one % conversion");
    // %d, %0d (same as %d), %Nd or %0Nd with N of 1 or 2 digits.
    size_t j = i + 1;
    if (j < text.size() && text[j] == '0') ++j;
    const size_t width_start = j;
    while (j < text.size() && j - width_start < 2 && text[j] >= '0' && text[j] <= '9') ++j;
    const bool width_ok = j == width_start || text[width_start] != '0';
    if (j >= text.size() || text[j] != 'd' || !width_ok)
      return make_error("'" + text + "' may hold only %d or %0Nd (N up to 99), and %% for '%'");
    p.spec = text.substr(i, j + 1 - i);
    found = true;
    i = j;
  }
  if (!found) return make_error("'" + text + "' needs one %d or %04d for the view number");
  return p;
}

std::string format_frame(const FramePattern& pattern, int index) {
  // spec is "%[0][N]d" with N <= 99 (parse_frame_pattern): at most 99
  // characters, or 11 for the number itself.
  char number[128];
  std::snprintf(number, sizeof(number), pattern.spec.c_str(), index);
  return pattern.prefix + number + pattern.suffix;
}

}  // namespace catmull::cli
