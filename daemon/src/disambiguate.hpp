// SPDX-License-Identifier: Apache-2.0
// Active disambiguation (issue 12 point 4, DESIGN.md §4.3): when an alignment attempt is
// ambiguous — two or more hypotheses of T_bim_map explain the map alike (a mirrored unit, a
// turned room) — find a viewpoint in the free space the LiDAR saw where they predict different
// observations, drive there, map, and let the aligner decide on the new evidence; or stay
// ambiguous and say which hypotheses remain and where they put the robot in the BIM.
//
// Prediction: from each candidate viewpoint a fan of rays (the LiDAR's 360 deg, a few
// elevations) is cast into the site map's mesh moved by each hypothesis (libcore's BVH ray
// caster). A ray where hypothesis i sees a surface that hypothesis j does not have there
// (nothing within disagree_m along that ray) is evidence against j if i is true: the aligner
// counts observed area off j's surfaces as contradiction. A pair is told apart only when each
// side would contradict the other, so the viewpoint's separation is min over pairs of
// min(against j | i, against i | j), as a share of the rays. Identical storeys or a truly
// symmetric room separate nowhere: the unit says so and never drives.
//
// Motion: the Explorer's free space (explore.hpp: per 5 deg azimuth, floor seen and no return at
// body height nearer) and its limits (explore.step_m, max_radius_m, clearance_m, goal_timeout_s,
// arrive_*): a viewpoint lies straight along a bin whose neighbours over the body's width are
// free to it plus clearance. The daemon sends each goal as NAV_GOAL in MAPPING (the projector
// gate stays dark) and stops on COMMAND stop. This unit only decides (no I/O, no clock).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "bimproj/bimproj.h"
#include "explore.hpp"
#include "localizer.hpp"

namespace bimprojd {

struct DisambiguateLimits {
  /// disambiguate.enable: on by default since the claim guard (below) holds every claim made
  /// standing still after ambiguity: without a move the robot would stay unaligned. The moves
  /// stay in seen free space within the explore.* limits, in MAPPING with the projector dark.
  bool enable = true;
  /// align.claim_guard: once an attempt was ambiguous, a claim stands only on evidence from a
  /// viewpoint the robot mapped from since (not within kFreshViewpointM of where the ambiguous
  /// attempt mapped) that can show the claim against every known rival; with or without
  /// `enable` (then the robot is moved by someone else, or stays ambiguous).
  bool guard = true;
  int64_t max_moves = 3;         ///< disambiguate.max_moves: viewpoints driven to before giving up
  double settle_s = 3.0;         ///< disambiguate.settle_s: mapping at a viewpoint before the attempt [s]
  double min_separation = 0.01;  ///< disambiguate.min_separation: share of rays each side must contradict
  double disagree_m = 0.3;       ///< predicted ranges this far apart disagree [m]
  double max_range_m = 12.0;     ///< rays are cast this far [m]: the map's useful range, capped ...
};

/// ... at map.max_range_m: a difference beyond what the LiDAR measures tells nothing apart.
inline DisambiguateLimits limits_for_range(DisambiguateLimits d, double map_max_range_m) {
  d.max_range_m = std::min(d.max_range_m, map_max_range_m);
  return d;
}

/// A candidate viewpoint and how well it separates the hypotheses.
struct Viewpoint {
  double x = 0, y = 0, yaw = 0;  ///< map frame [m, rad]
  double separation = 0;         ///< min over pairs (share of rays, 0..1)
  int rays = 0;                  ///< cast per hypothesis
};

/// Predicted ranges [m] (INFINITY = nothing within max_range) from `p_map` (sensor position,
/// map frame) along `dirs_map` (3 per ray, unit) under `T_bim_map`. `rc` is over the site map
/// (bim frame). Returns "" or the ray caster's error.
std::string predict_ranges(bimproj_raycaster* rc, const double T_bim_map[16], const double p_map[3],
                           const std::vector<double>& dirs_map, double max_range, std::vector<double>* t);

/// The LiDAR's fan: `azimuth_step` [rad] around, at each of `elevations` [rad]; 3 per ray.
std::vector<double> ray_fan(double azimuth_step, const std::vector<double>& elevations);

/// Separation of hypotheses from one viewpoint (min over pairs; see the file comment); with
/// `worst_pair` (may be null) the pair that separates least.
double separation(const std::vector<std::vector<double>>& ranges, double disagree_m, std::array<int, 2>* worst_pair);

/// The viewpoint among those reachable through seen free space (explore limits, around the
/// robot at (rx, ry), within max_radius of (sx, sy), not within 0.5 m of `visited`) that best
/// separates `hyps`, at sensor height `sensor_z` (map). false when none reaches
/// lim.min_separation; `*why` says so (best separation found, or no free space).
bool choose_viewpoint(bimproj_raycaster* rc, const std::vector<AlignHypothesis>& hyps,
                      const std::array<double, Explorer::kBins>& free_range, double rx, double ry, double sensor_z,
                      double sx, double sy, const std::vector<std::array<double, 2>>& visited, const ExploreLimits& lim,
                      const DisambiguateLimits& dl, Viewpoint* out, std::string* why);

/// Whether the map can hold the evidence for `claimed` over each of `others`: from some of
/// `viewpoints` (map xy, sensor at `sensor_z`), `claimed` predicts a surface the other lacks on at
/// least one ray (what, were `claimed` true, the map then shows against the other). A rival putting the robot
/// (`robot_map`) within 0.5 m and 5 deg of where `claimed` does is the same pose. false with `*why`.
bool claim_told_apart(bimproj_raycaster* rc, const double claimed[16], const std::vector<AlignHypothesis>& others,
                      const std::vector<std::array<double, 2>>& viewpoints, double sensor_z, const double robot_map[2],
                      const DisambiguateLimits& dl, std::string* why);

/// A viewpoint this far [m] from where an ambiguous attempt mapped is new evidence for the claim guard.
constexpr double kFreshViewpointM = 0.5;

/// Per pair (i < j, in order) of `ranges`: {share of rays where i sees a surface j lacks, the reverse}.
std::vector<std::array<double, 2>> pair_shares(const std::vector<std::vector<double>>& ranges, double disagree_m);

class Disambiguator {
 public:
  enum class Action { kNone, kGoal, kAttempt, kGaveUp };

  Disambiguator(const DisambiguateLimits& dl, const ExploreLimits& lim) : dl_(dl), lim_(lim) {}
  Disambiguator(const Disambiguator&) = delete;
  Disambiguator& operator=(const Disambiguator&) = delete;
  ~Disambiguator();

  /// A new site map (borrowed): the ray caster is rebuilt. Returns "" or why it cannot be.
  std::string set_site_map(const bimproj_site_map* site);
  /// The attempt kAttempt asked for could not start yet (the worker is busy): ask again next step.
  void defer_attempt() {
    if (phase_ == Phase::kAwait) phase_ = Phase::kSettling;
  }
  /// Tests: a ray caster over a hand-made mesh instead of a site map's (owned from here on).
  void set_raycaster_for_test(bimproj_raycaster* rc) {
    bimproj_raycaster_free(rc_);
    rc_ = rc;
    rc_error_.clear();
  }
  /// Forget the episode: an alignment accepted, a new local map, a reset. A stop holds.
  void reset();
  /// COMMAND stop: no more goals until rearm() (an `align` or `reset` command).
  void stop();
  void rearm() { stopped_ = false; }
  bool stopped() const { return stopped_; }
  /// A goal is out (the daemon cancels it when the episode ends).
  bool driving() const { return phase_ == Phase::kDriving; }
  bool gave_up() const { return phase_ == Phase::kGaveUp; }
  int moves() const { return moves_; }
  const Explorer::Goal& goal() const { return goal_; }
  const std::vector<AlignHypothesis>& hypotheses() const { return hyps_; }

  /// An attempt's verdict. Ambiguous with >= 2 `hyps`: the episode starts (or goes on with these
  /// hypotheses); a verdict awaited after a viewpoint makes the next one due. Other non-aligned
  /// verdicts after a viewpoint count as still ambiguous with the hypotheses known.
  /// `T_map_base` (may be null): where the robot was when the attempt's map was taken; an
  /// ambiguous verdict there (not one on the way to or settling at a viewpoint, whose own attempt
  /// weighs it) makes the claim guard wait for a viewpoint away from it.
  void on_verdict(bool ambiguous, const std::vector<AlignHypothesis>& hyps, const double* T_map_base = nullptr);

  /// The robot's pose now (every step while mapping): with hypotheses known, places at least
  /// kFreshViewpointM from where the last ambiguous attempt mapped (and from each other) become the
  /// viewpoints the claim guard weighs.
  void observe(const double T_map_base[16]);
  const std::vector<std::array<double, 2>>& fresh_viewpoints() const { return fresh_; }

  /// An aligned verdict while an episode is on (hypotheses known from an ambiguous attempt): the
  /// claim stands only if the viewpoints mapped from (visited and the robot's, `T_map_base`) can
  /// have told it apart from every known hypothesis and the attempt's `runner_up` (may be null);
  /// else false and `*why` — the aligner's margin then rests on noise, not on a difference seen.
  /// Without an episode: true. With `guard` the viewpoints are those mapped from since the last
  /// ambiguous attempt (fresh_viewpoints() and the robot's, if away from it): standing where it
  /// was ambiguous, no claim stands, whatever the margin.
  bool vet_claim(const double claimed[16], const AlignHypothesis* runner_up, const double T_map_base[16],
                 double sensor_z, std::string* why);

  /// vet_claim said no: the claim and its runner-up join the known hypotheses (at most 4), and the
  /// verdict counts as ambiguous (for the episode; the claim guard's baseline stays where the
  /// aligner was last ambiguous).
  void on_vetoed(const std::vector<AlignHypothesis>& add, const double T_map_base[16]);

  /// The claim guard or the episode holds hypotheses from an ambiguous attempt.
  bool holds_ambiguity() const { return (dl_.enable || dl_.guard) && !hyps_.empty(); }

  /// One decision with the robot at `T_map_base`: kGoal with `*goal`, kAttempt (map settled at
  /// the viewpoint: align now), kGaveUp once with `*note` (no distinguishing viewpoint, limits).
  /// `free_range` is the Explorer's, seen at (scan_x, scan_y); `sensor_z` the LiDAR height (map).
  Action step(int64_t now_us, const double T_map_base[16], bool stationary,
              const std::array<double, Explorer::kBins>& free_range, bool have_scan, double scan_x, double scan_y,
              double sensor_z, Explorer::Goal* goal, std::string* note);

 private:
  enum class Phase { kIdle, kPlan, kDriving, kSettling, kAwait, kGaveUp };
  DisambiguateLimits dl_;
  ExploreLimits lim_;
  bimproj_raycaster* rc_ = nullptr;
  std::string rc_error_ = "no site map";
  Phase phase_ = Phase::kIdle;
  bool stopped_ = false, started_ = false;
  double start_x_ = 0, start_y_ = 0;
  int moves_ = 0, next_id_ = 1;
  int64_t since_us_ = 0;
  Explorer::Goal goal_;
  std::vector<AlignHypothesis> hyps_;
  std::vector<std::array<double, 2>> visited_;
  bool have_amb_ = false;                     // amb_xy_ is set
  std::array<double, 2> amb_xy_{};            // where the last ambiguous attempt's map was taken
  std::vector<std::array<double, 2>> fresh_;  // viewpoints since, kFreshViewpointM apart
};

/// Where each hypothesis puts the robot at `robot_map` (map frame): "#1 S 12.4 at bim (10.62,
/// 2.81) yaw 160 deg in 'unit-e'; #2 ...". `region_name(x, y, z)` names the plan region holding the
/// robot's bim position, base height z ("" = none).
std::string describe_hypotheses(const std::vector<AlignHypothesis>& hyps, const double T_map_base[16],
                                const std::function<std::string(double, double, double)>& region_name);

/// Whether (x, y) is inside the polygon `xy` (x y pairs, either orientation).
bool in_polygon(const std::vector<double>& xy, double x, double y);

}  // namespace bimprojd
