// SPDX-License-Identifier: Apache-2.0
#include <algorithm>
#include <cmath>
#include "render/layout.hpp"

#include <cctype>
#include <cmath>
#include <cstring>

#include <Eigen/Geometry>

namespace bimproj::render {

namespace {

// A normal or in-plane direction shorter than this is taken as zero (inputs are unit-scale).
constexpr double kMinDirectionNorm = 1e-6;
// Input limits of a mark (the error messages spell the values).
constexpr double kMaxMarkSizeM = 100.0;
constexpr size_t kMaxTextChars = 256;
// Glyph proportions: stroke width as a fraction of the text height; lower case drawn at 70 %
// height and 85 % width (case-sensitive IFC GUIDs stay readable, see the font below).
constexpr double kGlyphStrokeOfHeight = 0.12;
constexpr double kLowerCaseHeight = 0.7;
constexpr double kLowerCaseWidth = 0.85;
// A stroke shorter than this is a dot [m]; its axes are then any in-plane pair.
constexpr double kMinStrokeLengthM = 1e-9;
// Cap on the pieces one stroke is cut into for per-vertex distortion (a guard against a huge
// stroke with a tiny max_piece, not a value any real layout reaches).
constexpr int kMaxStrokePieces = 4096;

bool finite3(const double* p) { return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]); }

Error unit_normal(const double* normal, Eigen::Vector3d* n) {
  if (!normal) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "normal is NULL");
  if (!finite3(normal)) return make_error(BIMPROJ_E_NOT_FINITE, "normal is NaN or infinite");
  Eigen::Vector3d v(normal[0], normal[1], normal[2]);
  if (!(v.norm() > kMinDirectionNorm)) return make_error(BIMPROJ_E_GEOMETRY, "normal has zero length");
  *n = v.normalized();
  return Error::ok();
}

// A small stroke font of our own: glyphs on a 3 x 5 grid of points "xy" (x 0..2 right,
// y 0..4 up), polylines separated by spaces. Boxy on purpose: legible at 1-2 cm letter
// heights from a projector, and few strokes to draw. Lower case is drawn as upper case at
// 70 % height so case-sensitive IFC GUIDs stay readable.
const char* glyph(char c) {
  switch (c) {
    case '0': return "0020240400 0024";
    case '1': return "031410 0020";
    case '2': return "042422020020";
    case '3': return "04242000 0222";
    case '4': return "040222 2420";
    case '5': return "240403232000";
    case '6': return "240400202202";
    case '7': return "042420";
    case '8': return "0020240400 0222";
    case '9': return "002024040222";
    case 'A': return "0003142320 0222";
    case 'B': return "000414231202 12211000";
    case 'C': return "24040020";
    case 'D': return "00041423211000";
    case 'E': return "24040020 0212";
    case 'F': return "240400 0212";
    case 'G': return "240400202212";
    case 'H': return "0004 2024 0222";
    case 'I': return "0424 1410 0020";
    case 'J': return "042421100001";
    case 'K': return "0004 240220";
    case 'L': return "040020";
    case 'M': return "0004122420";
    case 'N': return "00042024";
    case 'O': return "0020240400";
    case 'P': return "0004242202";
    case 'Q': return "0020240400 1120";
    case 'R': return "0004242202 1220";
    case 'S': return "240402222000";
    case 'T': return "0424 1410";
    case 'U': return "04002024";
    case 'V': return "041024";
    case 'W': return "0400122024";
    case 'X': return "0024 0420";
    case 'Y': return "041224 1210";
    case 'Z': return "04240020";
    case '-': return "0222";
    case '_': return "0020";
    case '.': return "1011";
    case ',': return "1100";
    case ':': return "1011 1314";
    case '/': return "0024";
    case '+': return "0222 1113";
    case '=': return "0121 0323";
    case '(': return "24131120";
    case ')': return "04131100";
    case '$': return "240402222000 1014";
    case ' ': return "";
    default: return "0020240400 0024 0420";  // a crossed box: "a character I cannot draw"
  }
}

}  // namespace

Error outline_strokes(const double* normal, const double* vertices, size_t nv, const uint32_t* ring_start,
                      size_t num_rings, std::vector<Stroke>* out) {
  Eigen::Vector3d n;
  if (auto e = unit_normal(normal, &n)) return e;
  if (!vertices || nv == 0) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "outline has no vertices");
  if (num_rings > 0 && !ring_start) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "ring_start is NULL");
  for (size_t i = 0; i < nv; ++i)
    if (!finite3(vertices + 3 * i))
      return make_error(BIMPROJ_E_NOT_FINITE, "outline vertex " + std::to_string(i) + " is NaN or infinite");
  std::vector<size_t> starts;
  if (num_rings == 0) {
    starts.push_back(0);
  } else {
    if (ring_start[0] != 0) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "ring_start[0] must be 0");
    for (size_t r = 0; r < num_rings; ++r) {
      if (ring_start[r] >= nv) return make_error(BIMPROJ_E_OUT_OF_RANGE, "ring_start beyond the vertices");
      if (r > 0 && ring_start[r] <= ring_start[r - 1])
        return make_error(BIMPROJ_E_INVALID_ARGUMENT, "ring_start must be strictly increasing");
      starts.push_back(ring_start[r]);
    }
  }
  starts.push_back(nv);
  std::vector<Stroke> add;
  for (size_t r = 0; r + 1 < starts.size(); ++r) {
    const size_t s = starts[r], m = starts[r + 1] - s;
    if (m < 2) return make_error(BIMPROJ_E_GEOMETRY, "ring " + std::to_string(r) + " has fewer than 2 vertices");
    for (size_t i = 0; i < m; ++i) {
      const double* a = vertices + 3 * (s + i);
      const double* b = vertices + 3 * (s + (i + 1) % m);
      if (m == 2 && i == 1) break;  // a two-vertex ring is one segment, not two on top of each other
      add.push_back({Eigen::Vector3d(a[0], a[1], a[2]), Eigen::Vector3d(b[0], b[1], b[2]), n, 0.0});
    }
  }
  out->insert(out->end(), add.begin(), add.end());
  return Error::ok();
}

Error mark_strokes(int kind, const double* position, const double* direction, const double* normal, double size,
                   const char* text, std::vector<Stroke>* out) {
  if (kind < 1 || kind > 3)
    return make_error(BIMPROJ_E_INVALID_ARGUMENT, "mark kind must be 1 (cross), 2 (label) or 3 (element id)");
  if (!position || !direction) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "position or direction is NULL");
  if (!finite3(position) || !finite3(direction) || !std::isfinite(size))
    return make_error(BIMPROJ_E_NOT_FINITE, "mark position, direction or size is NaN or infinite");
  if (!(size > 0.0 && size < kMaxMarkSizeM))
    return make_error(BIMPROJ_E_OUT_OF_RANGE, "mark size must be in (0, 100) m");
  Eigen::Vector3d n;
  if (auto e = unit_normal(normal, &n)) return e;
  Eigen::Vector3d d(direction[0], direction[1], direction[2]);
  d -= d.dot(n) * n;  // into the plane: a slightly off direction must not tilt the glyphs off the wall
  if (!(d.norm() > kMinDirectionNorm))
    return make_error(BIMPROJ_E_GEOMETRY, "mark direction is (anti)parallel to the normal");
  d.normalize();
  const Eigen::Vector3d up = n.cross(d);
  const Eigen::Vector3d p(position[0], position[1], position[2]);
  if (kind == 1) {
    out->push_back({p - 0.5 * size * d, p + 0.5 * size * d, n, 0.0});
    out->push_back({p - 0.5 * size * up, p + 0.5 * size * up, n, 0.0});
    return Error::ok();
  }
  if (!text) return make_error(BIMPROJ_E_INVALID_ARGUMENT, "text is NULL");
  const size_t len = std::strlen(text);
  if (len > kMaxTextChars) return make_error(BIMPROJ_E_OUT_OF_RANGE, "text longer than 256 characters");
  const double unit = size / 4.0;                     // glyph grid step: 4 steps = text height
  const double stroke = kGlyphStrokeOfHeight * size;  // glyph stroke width on the surface
  const double advance = 3.0 * unit;                  // 2 steps of glyph + 1 of spacing
  const double total = len > 0 ? (3.0 * len - 1.0) * unit : 0.0;
  // Labels stand on their anchor (it is above the outline), ids hang from it (below).
  const Eigen::Vector3d origin = p - 0.5 * total * d - (kind == 3 ? size : 0.0) * up;
  for (size_t i = 0; i < len; ++i) {
    char c = text[i];
    double scale = 1.0;
    if (std::islower(static_cast<unsigned char>(c))) {
      c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
      scale = kLowerCaseHeight;
    }
    const char* g = glyph(c);
    const Eigen::Vector3d o = origin + static_cast<double>(i) * advance * d;
    auto pt = [&](const char* q) {
      const double gx = (q[0] - '0') * unit * (scale < 1.0 ? kLowerCaseWidth : 1.0), gy = (q[1] - '0') * unit * scale;
      return Eigen::Vector3d(o + gx * d + gy * up);
    };
    for (const char* s = g; *s;) {
      if (*s == ' ') {
        ++s;
        continue;
      }
      const char* e = s;
      while (*e && *e != ' ') ++e;
      for (const char* q = s; q + 4 <= e; q += 2) out->push_back({pt(q), pt(q + 2), n, stroke});
      s = e;
    }
  }
  return Error::ok();
}

void stroke_quads(const Stroke& s, double default_width, const Eigen::Vector3d& origin, std::vector<GpuVertex>* out,
                  double max_piece) {
  const double w = s.width > 0 ? s.width : default_width;
  const double h = 0.5 * w;
  Eigen::Vector3d t = s.b - s.a;
  const double len = t.norm();
  Eigen::Vector3d side;
  if (len > kMinStrokeLengthM) {
    t /= len;
    side = s.n.cross(t);
  } else {  // a dot: any in-plane pair of axes
    t = s.n.unitOrthogonal();
    side = s.n.cross(t);
  }
  // Square caps (extend by half the width) so that corners of outlines close without gaps.
  const Eigen::Vector3d a = s.a - h * t - origin, b = s.b + h * t - origin;
  const float len_h = static_cast<float>((len + w) / h);
  const int n =
      max_piece > 0 ? std::max(1, std::min(kMaxStrokePieces, static_cast<int>(std::ceil((len + w) / max_piece)))) : 1;
  for (int i = 0; i < n; ++i) {
    const double f0 = static_cast<double>(i) / n, f1 = static_cast<double>(i + 1) / n;
    const Eigen::Vector3d c0 = a + f0 * (b - a), c1 = a + f1 * (b - a);
    const Eigen::Vector3d centre[4] = {c0, c0, c1, c1}, off[4] = {-h * side, h * side, h * side, -h * side};
    const float side_sign[4] = {-1, 1, 1, -1};
    const float end_sign[4] = {i == 0 ? -1.0f : 0.0f, i == 0 ? -1.0f : 0.0f, i == n - 1 ? 1.0f : 0.0f,
                               i == n - 1 ? 1.0f : 0.0f};
    const float us[4] = {static_cast<float>(f0 * len_h), static_cast<float>(f0 * len_h), static_cast<float>(f1 * len_h),
                         static_cast<float>(f1 * len_h)};
    const int idx[6] = {0, 1, 2, 0, 2, 3};
    for (int k : idx) {
      GpuVertex v;
      for (int j = 0; j < 3; ++j) {
        v.p[j] = static_cast<float>(centre[k][j]);
        v.n[j] = static_cast<float>(s.n[j]);
        v.side[j] = static_cast<float>(off[k][j]);
        v.along[j] = static_cast<float>(h * t[j]);
      }
      v.edge[0] = side_sign[k];
      v.edge[1] = end_sign[k];
      v.edge[2] = len_h;
      v.u = (i == n - 1 && k >= 2) ? len_h : us[k];
      out->push_back(v);
    }
  }
}

}  // namespace bimproj::render
