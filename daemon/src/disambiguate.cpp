// SPDX-License-Identifier: Apache-2.0
#include "disambiguate.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "pose_math.hpp"

namespace bimprojd {
namespace {

constexpr double kPi = 3.14159265358979323846;

// The fan cast from each viewpoint: 5 deg around (the Explorer's bins), six elevations across an
// OS1's +-22.5 deg, 432 rays. It is a sparse proxy for where the hypotheses differ, not the
// evidence itself: the dense sweeps taken there are, weighed by the aligner. The default
// min_separation (1 %, 4-5 rays, about 0.2 m^2 of wall per ray cell set at 2 m) is what the
// mirrored-house scenario needed: at 3 % none of its 81 reachable viewpoints counted (best 0.7 %).
const std::vector<double>& default_fan() {
  static const std::vector<double> fan = ray_fan(2 * kPi / Explorer::kBins, {-0.35, -0.21, -0.07, 0.07, 0.21, 0.35});
  return fan;
}

// Two hypotheses are the same pose when they put the robot within 0.5 m and 5 deg of each other
// (refined a little differently between attempts, or drifted with the odometry): judged at the
// robot, not by T_bim_map's translation, which a small yaw difference swings by metres when the
// map frame's origin is far away.
bool same_pose(const double A[16], const double B[16], const double robot_map[2]) {
  const double ax = A[0] * robot_map[0] + A[1] * robot_map[1] + A[3],
               ay = A[4] * robot_map[0] + A[5] * robot_map[1] + A[7];
  const double bx = B[0] * robot_map[0] + B[1] * robot_map[1] + B[3],
               by = B[4] * robot_map[0] + B[5] * robot_map[1] + B[7];
  return std::hypot(ax - bx, ay - by) < 0.5 && std::fabs(A[11] - B[11]) < 0.5 &&
         std::fabs(wrap(std::atan2(A[4], A[0]) - std::atan2(B[4], B[0]))) < 0.0873;
}

}  // namespace

std::vector<double> ray_fan(double azimuth_step, const std::vector<double>& elevations) {
  std::vector<double> d;
  const int n = std::max(1, static_cast<int>(std::lround(2 * kPi / azimuth_step)));
  for (int k = 0; k < n; ++k) {
    const double a = -kPi + (k + 0.5) * 2 * kPi / n;
    for (double e : elevations) {
      d.push_back(std::cos(e) * std::cos(a));
      d.push_back(std::cos(e) * std::sin(a));
      d.push_back(std::sin(e));
    }
  }
  return d;
}

std::string predict_ranges(bimproj_raycaster* rc, const double T[16], const double p[3],
                           const std::vector<double>& dirs, double max_range, std::vector<double>* t) {
  const size_t n = dirs.size() / 3;
  double o[3];
  for (int r = 0; r < 3; ++r) o[r] = T[4 * r] * p[0] + T[4 * r + 1] * p[1] + T[4 * r + 2] * p[2] + T[4 * r + 3];
  std::vector<double> d(dirs.size());
  for (size_t i = 0; i < n; ++i)
    for (int r = 0; r < 3; ++r)
      d[3 * i + r] = T[4 * r] * dirs[3 * i] + T[4 * r + 1] * dirs[3 * i + 1] + T[4 * r + 2] * dirs[3 * i + 2];
  t->assign(n, std::numeric_limits<double>::infinity());
  // t_min: the LiDAR's own minimum range; nothing nearer is measured.
  if (bimproj_raycaster_cast(rc, o, d.data(), n, 0.3, max_range, t->data(), nullptr, nullptr, nullptr) != BIMPROJ_OK)
    return std::string("ray cast failed: ") + bimproj_raycaster_last_error(rc);
  return "";
}

std::vector<std::array<double, 2>> pair_shares(const std::vector<std::vector<double>>& ranges, double disagree_m) {
  std::vector<std::array<double, 2>> out;
  for (size_t i = 0; i < ranges.size(); ++i)
    for (size_t j = i + 1; j < ranges.size(); ++j) {
      const size_t n = std::min(ranges[i].size(), ranges[j].size());
      size_t against[2] = {0, 0};
      for (size_t k = 0; k < n; ++k) {
        const double a = ranges[i][k], b = ranges[j][k];
        if (std::isfinite(a) && std::isfinite(b) && std::fabs(a - b) <= disagree_m) continue;
        if (std::isfinite(a)) ++against[0];
        if (std::isfinite(b)) ++against[1];
      }
      out.push_back({n ? double(against[0]) / double(n) : 0.0, n ? double(against[1]) / double(n) : 0.0});
    }
  return out;
}

double separation(const std::vector<std::vector<double>>& ranges, double disagree_m, std::array<int, 2>* worst) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < ranges.size(); ++i)
    for (size_t j = i + 1; j < ranges.size(); ++j) {
      const size_t n = std::min(ranges[i].size(), ranges[j].size());
      if (n == 0) return 0;
      // against[0]: rays where i sees a surface j lacks (evidence against j if i is true).
      size_t against[2] = {0, 0};
      for (size_t k = 0; k < n; ++k) {
        const double a = ranges[i][k], b = ranges[j][k];
        const bool differ = !(std::isfinite(a) && std::isfinite(b) && std::fabs(a - b) <= disagree_m);
        if (!differ) continue;
        if (std::isfinite(a)) ++against[0];
        if (std::isfinite(b)) ++against[1];
      }
      const double s = double(std::min(against[0], against[1])) / double(n);
      if (s < best) {
        best = s;
        if (worst) *worst = {int(i), int(j)};
      }
    }
  return std::isfinite(best) ? best : 0;
}

namespace {

// Directional shares of every pair from one viewpoint, for all hypotheses.
std::string shares_at(bimproj_raycaster* rc, const std::vector<AlignHypothesis>& hyps, double x, double y, double z,
                      double max_range, double disagree_m, std::vector<std::array<double, 2>>* out) {
  std::vector<std::vector<double>> ranges(hyps.size());
  const double p[3] = {x, y, z};
  for (size_t h = 0; h < hyps.size(); ++h) {
    const std::string e = predict_ranges(rc, hyps[h].T_bim_map, p, default_fan(), max_range, &ranges[h]);
    if (!e.empty()) return e;
  }
  *out = pair_shares(ranges, disagree_m);
  return "";
}

// Completing the separation beats progress towards it; then more progress, more gain; ties go to
// the nearer viewpoint (less driving, less odometry drift). best_joint < 0: nothing yet.
bool better_viewpoint(double joint, int progress, double gain, double d, double best_joint, int best_progress,
                      double best_gain, double best_d, double thr) {
  if (best_joint < 0) return true;
  const bool done = joint >= thr, best_done = best_joint >= thr;
  if (done != best_done) return done;
  if (done) return joint > best_joint + 1e-9 || (std::fabs(joint - best_joint) <= 1e-9 && d < best_d);
  if (progress != best_progress) return progress > best_progress;
  return gain > best_gain + 1e-9 || (std::fabs(gain - best_gain) <= 1e-9 && d < best_d);
}

}  // namespace

bool choose_viewpoint(bimproj_raycaster* rc, const std::vector<AlignHypothesis>& hyps,
                      const std::array<double, Explorer::kBins>& range, double rx, double ry, double sensor_z,
                      double sx, double sy, const std::vector<std::array<double, 2>>& visited, const ExploreLimits& lim,
                      const DisambiguateLimits& dl, Viewpoint* out, std::string* why) {
  if (!rc) {
    *why = "no site map to predict observations with";
    return false;
  }
  if (hyps.size() < 2) {
    *why = "fewer than two hypotheses";
    return false;
  }
  const double thr = dl.min_separation;
  // What the map already holds: the best share of each pair and direction over the viewpoints
  // mapped from. A pair is told apart once each direction reached thr at some viewpoint (the
  // aligner weighs the whole map), so a viewpoint may complete what an earlier one began.
  std::vector<std::array<double, 2>> have;
  for (const auto& v : visited) {
    std::vector<std::array<double, 2>> sh;
    const std::string e = shares_at(rc, hyps, v[0], v[1], sensor_z, dl.max_range_m, dl.disagree_m, &sh);
    if (!e.empty()) {
      *why = e;
      return false;
    }
    if (have.empty()) have.assign(sh.size(), {0.0, 0.0});
    for (size_t p = 0; p < sh.size(); ++p)
      for (int d = 0; d < 2; ++d) have[p][size_t(d)] = std::max(have[p][size_t(d)], sh[p][size_t(d)]);
  }
  constexpr int kBins = Explorer::kBins;
  // The body's width as bins, as the Explorer counts it for a move of step_m.
  const int half = Explorer::body_half_bins(lim);
  // Per candidate: joint = min over pairs and directions of the share with it added (>= thr:
  // this viewpoint completes the separation); progress = pair-directions it brings to thr that
  // the map lacks (a step towards it when no single viewpoint completes it).
  struct Best {
    double joint = -1;
    int progress = 0;
    double gain = 0, dist = 0;
    Viewpoint v;
  } best;
  int candidates = 0;
  for (int b = 0; b < kBins; ++b) {
    double free = std::numeric_limits<double>::infinity();
    for (int k = -half; k <= half; ++k) free = std::min(free, range[size_t((b + k + kBins) % kBins)]);
    const double a = Explorer::bin_azimuth(b);
    // Viewpoints every step_m out along the bin while the seen free space holds the body.
    for (double d = lim.step_m; d + lim.clearance_m <= free + 1e-9; d += lim.step_m) {
      const double x = rx + d * std::cos(a), y = ry + d * std::sin(a);
      if (std::hypot(x - sx, y - sy) > lim.max_radius_m) break;
      bool near = false;
      for (const auto& v : visited) near = near || std::hypot(x - v[0], y - v[1]) < 0.5;
      if (near) continue;
      ++candidates;
      std::vector<std::array<double, 2>> sh;
      const std::string e = shares_at(rc, hyps, x, y, sensor_z, dl.max_range_m, dl.disagree_m, &sh);
      if (!e.empty()) {
        *why = e;
        return false;
      }
      double joint = std::numeric_limits<double>::infinity(), gain = 0;
      int progress = 0;
      for (size_t p = 0; p < sh.size(); ++p)
        for (int dd = 0; dd < 2; ++dd) {
          const double h0 = have.empty() ? 0.0 : have[p][size_t(dd)], c = std::max(h0, sh[p][size_t(dd)]);
          joint = std::min(joint, c);
          if (h0 < thr && c >= thr) ++progress;
          gain += std::min(c, thr) - std::min(h0, thr);
        }
      if (better_viewpoint(joint, progress, gain, d, best.joint, best.progress, best.gain, best.dist, thr)) {
        best.joint = joint, best.progress = progress, best.gain = gain, best.dist = d;
        best.v.x = x, best.v.y = y, best.v.yaw = a;
        best.v.separation = joint;
        best.v.rays = int(default_fan().size() / 3);
      }
    }
  }
  char b[220];
  if (candidates == 0) {
    std::snprintf(b, sizeof b,
                  "no viewpoint in seen free space (%.2f m free + %.2f m clearance) within explore.max_radius_m",
                  lim.step_m, lim.clearance_m);
    *why = b;
    return false;
  }
  if (best.joint < thr && best.progress == 0) {
    std::snprintf(b, sizeof b,
                  "no viewpoint tells the hypotheses apart: of %d in seen free space none adds %.1f %% of the rays as "
                  "evidence against one of them (disambiguate.min_separation; best joint separation %.1f %%)",
                  candidates, 100 * thr, 100 * std::max(0.0, best.joint));
    *why = b;
    return false;
  }
  *out = best.v;
  return true;
}

bool claim_told_apart(bimproj_raycaster* rc, const double claimed[16], const std::vector<AlignHypothesis>& others,
                      const std::vector<std::array<double, 2>>& viewpoints, double sensor_z, const double robot_map[2],
                      const DisambiguateLimits& dl, std::string* why) {
  if (!rc) {
    *why = "no site map to predict observations with";
    return false;
  }
  for (const AlignHypothesis& o : others) {
    if (same_pose(o.T_bim_map, claimed, robot_map)) continue;  // no rival
    std::vector<AlignHypothesis> pair(2);
    std::copy(claimed, claimed + 16, pair[0].T_bim_map);
    pair[1] = o;
    double best = 0;
    for (const auto& v : viewpoints) {
      std::vector<std::array<double, 2>> sh;
      const std::string e = shares_at(rc, pair, v[0], v[1], sensor_z, dl.max_range_m, dl.disagree_m, &sh);
      if (!e.empty()) {
        *why = e;
        return false;
      }
      best = std::max(best, sh[0][0]);  // claimed sees a surface the rival lacks: evidence against the rival
    }
    // Not a threshold: the fan is coarse and the aligner weighs the dense map. What is refused is
    // a claim over a rival that predicts exactly what the claim does from everywhere the robot
    // mapped from (not one ray apart) — there the map cannot hold evidence, only noise.
    if (best <= 0) {
      char b[200];
      const double* T = o.T_bim_map;
      std::snprintf(
          b, sizeof b,
          "no viewpoint mapped from shows where it and the hypothesis with the robot at bim (%.2f, %.2f) differ "
          "(on none of the %d rays from each)",
          T[0] * robot_map[0] + T[1] * robot_map[1] + T[3], T[4] * robot_map[0] + T[5] * robot_map[1] + T[7],
          int(default_fan().size() / 3));
      *why = b;
      return false;
    }
  }
  return true;
}

Disambiguator::~Disambiguator() { bimproj_raycaster_free(rc_); }

std::string Disambiguator::set_site_map(const bimproj_site_map* site) {
  bimproj_raycaster_free(rc_);
  rc_ = nullptr;
  reset();
  if (!site) return rc_error_ = "no site map";
  if (bimproj_raycaster_new_from_site_map(site, &rc_) != BIMPROJ_OK) {
    rc_ = nullptr;
    return rc_error_ = "the site map has no mesh to predict observations with";
  }
  rc_error_.clear();
  return "";
}

void Disambiguator::reset() {
  phase_ = Phase::kIdle;
  started_ = false;
  moves_ = 0;
  hyps_.clear();
  visited_.clear();
  have_amb_ = false;
  fresh_.clear();
}

void Disambiguator::stop() {
  stopped_ = true;
  if (phase_ == Phase::kDriving || phase_ == Phase::kSettling) phase_ = Phase::kPlan;  // resumes only when rearmed
}

void Disambiguator::on_verdict(bool ambiguous, const std::vector<AlignHypothesis>& hyps, const double* T) {
  if (!dl_.enable && !dl_.guard) return;
  if (ambiguous && hyps.size() >= 2) hyps_ = hyps;
  if (ambiguous && T && !hyps_.empty() && phase_ != Phase::kDriving && phase_ != Phase::kSettling) {
    // The evidence of this place is spent: what a later claim rests on must be seen elsewhere.
    have_amb_ = true;
    amb_xy_ = {T[3], T[7]};
    fresh_.clear();
  }
  if (!dl_.enable) return;
  switch (phase_) {
    case Phase::kIdle:
      if (ambiguous && hyps.size() >= 2) phase_ = Phase::kPlan;
      break;
    case Phase::kAwait:
      phase_ = Phase::kPlan;  // the viewpoint did not settle it: the next one
      break;
    default: break;  // driving or settling: automatic attempts meanwhile only refresh the hypotheses
  }
}

Disambiguator::Action Disambiguator::step(int64_t now_us, const double T[16], bool stationary,
                                          const std::array<double, Explorer::kBins>& free_range, bool have_scan,
                                          double scan_x, double scan_y, double sensor_z, Explorer::Goal* out,
                                          std::string* note) {
  if (!dl_.enable || stopped_) return Action::kNone;
  const double x = T[3], y = T[7], yaw = yaw_of(T);
  switch (phase_) {
    case Phase::kIdle:
    case Phase::kAwait:
    case Phase::kGaveUp: return Action::kNone;
    case Phase::kDriving: {
      const bool arrived = std::hypot(x - goal_.x, y - goal_.y) <= lim_.arrive_m &&
                           std::fabs(wrap(yaw - goal_.yaw)) <= lim_.arrive_rad && stationary;
      const bool late = static_cast<double>(now_us - since_us_) > lim_.goal_timeout_s * 1e6;
      if (!arrived && !late) return Action::kNone;
      visited_.push_back({x, y});
      if (late && !arrived && note)
        *note = goal_.id + " not reached in " + std::to_string(int(lim_.goal_timeout_s)) + " s";
      phase_ = Phase::kSettling;
      since_us_ = now_us;
      return Action::kNone;
    }
    case Phase::kSettling:
      // Sweeps from the viewpoint into the map before the attempt that weighs them.
      if (static_cast<double>(now_us - since_us_) < dl_.settle_s * 1e6) return Action::kNone;
      phase_ = Phase::kAwait;
      return Action::kAttempt;
    case Phase::kPlan: break;
  }
  if (!started_) {
    started_ = true;
    start_x_ = x, start_y_ = y;
    visited_.push_back({x, y});  // where the ambiguity was found: nothing new to see there
  }
  if (moves_ >= dl_.max_moves) {
    phase_ = Phase::kGaveUp;
    if (note)
      *note = "disambiguate.max_moves (" + std::to_string(dl_.max_moves) + ") viewpoints visited, still ambiguous";
    return Action::kGaveUp;
  }
  if (!rc_) {
    phase_ = Phase::kGaveUp;
    if (note) *note = rc_error_;
    return Action::kGaveUp;
  }
  // The free space must be seen from here (a sweep since the last move), and the body still.
  if (!have_scan || std::hypot(x - scan_x, y - scan_y) > 0.3 || !stationary) return Action::kNone;
  Viewpoint v;
  std::string why;
  if (!choose_viewpoint(rc_, hyps_, free_range, x, y, sensor_z, start_x_, start_y_, visited_, lim_, dl_, &v, &why)) {
    phase_ = Phase::kGaveUp;
    if (note) *note = why;
    return Action::kGaveUp;
  }
  char id[32];
  std::snprintf(id, sizeof id, "disambiguate-%d", next_id_++);
  goal_ = Explorer::Goal{id, v.x, v.y, v.yaw, false};
  ++moves_;
  phase_ = Phase::kDriving;
  since_us_ = now_us;
  *out = goal_;
  if (note) {
    char b[96];
    std::snprintf(b, sizeof b, "separates %.1f %% of %d rays", 100 * v.separation, v.rays);
    *note = b;
  }
  return Action::kGoal;
}

void Disambiguator::observe(const double T[16]) {
  if (!dl_.guard || hyps_.empty() || !have_amb_) return;
  const double x = T[3], y = T[7];
  if (std::hypot(x - amb_xy_[0], y - amb_xy_[1]) < kFreshViewpointM) return;
  for (const auto& v : fresh_)
    if (std::hypot(x - v[0], y - v[1]) < kFreshViewpointM) return;
  constexpr size_t kMaxFresh = 64;  // ray casts per claim stay bounded on a long drive
  if (fresh_.size() < kMaxFresh) fresh_.push_back({x, y});
}

void Disambiguator::on_vetoed(const std::vector<AlignHypothesis>& add, const double T_map_base[16]) {
  const double robot[2] = {T_map_base[3], T_map_base[7]};
  for (const AlignHypothesis& h : add) {
    bool known = false;
    for (const AlignHypothesis& k : hyps_) known = known || same_pose(k.T_bim_map, h.T_bim_map, robot);
    if (!known && hyps_.size() < 4) hyps_.push_back(h);
  }
  // Not where the ambiguity was found: the guard's own refusal moves no baseline (else a claim
  // refused on the way would spend each place the robot passes and no viewpoint would count).
  on_verdict(true, {});
}

bool Disambiguator::vet_claim(const double claimed[16], const AlignHypothesis* runner_up, const double T[16],
                              double sensor_z, std::string* why) {
  if (!holds_ambiguity()) return true;  // no ambiguity seen: the aligner's verdict stands alone
  std::vector<AlignHypothesis> others = hyps_;
  if (runner_up) others.push_back(*runner_up);
  const double robot[2] = {T[3], T[7]};
  std::vector<std::array<double, 2>> views;
  if (dl_.guard) {
    // Only what was seen since the ambiguous attempt can have told the hypotheses apart: the
    // margin of a claim made where the robot stood then grows from sway and as-built noise (the
    // mirrored house at 60 s claimed the wrong unit so, standing still).
    views = fresh_;
    if (!have_amb_ || std::hypot(robot[0] - amb_xy_[0], robot[1] - amb_xy_[1]) >= kFreshViewpointM)
      views.push_back({robot[0], robot[1]});
    if (views.empty()) {
      char b[200];
      std::snprintf(b, sizeof b,
                    "no viewpoint mapped from since the ambiguous attempt: the robot is within %.1f m of where it was "
                    "ambiguous, so the margin rests on the same evidence",
                    kFreshViewpointM);
      *why = b;
      return false;
    }
  } else {
    views = visited_;
    views.push_back({robot[0], robot[1]});
  }
  return claim_told_apart(rc_, claimed, others, views, sensor_z, robot, dl_, why);
}

std::string describe_hypotheses(const std::vector<AlignHypothesis>& hyps, const double T_map_base[16],
                                const std::function<std::string(double, double, double)>& region_name) {
  std::string s;
  for (size_t i = 0; i < hyps.size(); ++i) {
    double T[16];
    bimproj_transform_compose(hyps[i].T_bim_map, T_map_base, T);
    const std::string where = region_name ? region_name(T[3], T[7], T[11]) : "";
    char b[200];
    std::snprintf(b, sizeof b, "%s#%zu S %.1f: robot at bim (%.2f, %.2f, %.2f) yaw %.0f deg%s%s%s", i ? "; " : "",
                  i + 1, hyps[i].score, T[3], T[7], T[11], yaw_of(T) * 180 / kPi, where.empty() ? "" : " in '",
                  where.c_str(), where.empty() ? "" : "'");
    s += b;
  }
  return s;
}

bool in_polygon(const std::vector<double>& xy, double x, double y) {
  const size_t n = xy.size() / 2;
  bool in = false;
  for (size_t i = 0, j = n ? n - 1 : 0; i < n; j = i++) {
    const double xi = xy[2 * i], yi = xy[2 * i + 1], xj = xy[2 * j], yj = xy[2 * j + 1];
    if ((yi > y) != (yj > y) && x < (xj - xi) * (y - yi) / (yj - yi) + xi) in = !in;
  }
  return in;
}

}  // namespace bimprojd
