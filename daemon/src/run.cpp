// SPDX-License-Identifier: Apache-2.0
#include "run.hpp"

#include <cmath>
#include <sstream>

namespace bimprojd {

using G = bimproj::run_goal_t;
using S = bimproj::run_summary_t;

const char* run_goal_outcome_name(int8_t o) {
  switch (o) {
    case G::OUTCOME_PROJECTED: return "projected";
    case G::OUTCOME_FAILED: return "failed";
    case G::OUTCOME_SKIPPED: return "skipped";
    case G::OUTCOME_NOT_RUN: return "not run";
  }
  return "?";
}

const char* run_outcome_name(int8_t o) {
  switch (o) {
    case S::OUTCOME_COMPLETE: return "complete";
    case S::OUTCOME_PARTIAL: return "partial";
    case S::OUTCOME_STOPPED: return "stopped";
    case S::OUTCOME_ABORTED: return "aborted";
  }
  return "?";
}

void RunBook::start(int64_t run_id, const bimproj::plan_t& plan, int64_t now_us) {
  *this = RunBook{};
  active_ = true;
  run_id_ = run_id;
  start_us_ = now_us;
  plan_id_ = plan.plan_id;
  for (size_t i = 0; i < plan.goals.size(); ++i) {
    RunGoal g;
    g.id = plan.goals[i].id;
    goals_.push_back(g);
    queue_.push_back(static_cast<int>(i));
  }
}

RunGoal* RunBook::begin_next(int64_t now_us) {
  current_ = -1;
  if (queue_.empty() && !retry_pass_) {
    // The retry pass: each goal that failed once gets one more attempt, in plan order. A goal
    // skipped with `next` was the operator's choice and is not retried.
    retry_pass_ = true;
    for (size_t i = 0; i < goals_.size(); ++i)
      if (goals_[i].outcome == G::OUTCOME_FAILED && goals_[i].attempts == 1) queue_.push_back(static_cast<int>(i));
  }
  if (queue_.empty()) return nullptr;
  current_ = queue_.front();
  queue_.pop_front();
  RunGoal& g = goals_[static_cast<size_t>(current_)];
  const int attempts = g.attempts + 1;
  const std::string id = g.id;
  g = RunGoal{};  // a retry's times and figures are its own
  g.id = id;
  g.attempts = attempts;
  g.goto_us = now_us;
  return &g;
}

void RunBook::end_current(int8_t outcome, const std::string& reason, int64_t now_us) {
  RunGoal* g = current();
  if (!g) return;
  g->outcome = outcome;
  g->reason = reason;
  g->done_us = now_us;
  current_ = -1;
}

bimproj::run_summary_t RunBook::finish(int outcome, const std::string& reason, const std::string& site_id,
                                       int64_t now_us) {
  S s{};
  s.utime = now_us;
  s.run_id = run_id_;
  s.plan_id = plan_id_;
  s.site_id = site_id;
  s.reason = reason.substr(0, 1000);
  s.start_utime = start_us_;
  s.aligned_utime = aligned_us_;
  int projected = 0;
  for (const RunGoal& g : goals_) {
    G m{};
    m.goal_id = g.id;
    m.outcome = g.outcome;
    m.reason = g.reason.substr(0, 1000);
    m.attempts = g.attempts;
    m.goto_utime = g.goto_us;
    m.arrival_utime = g.arrival_us;
    m.relocalized_utime = g.relocalized_us;
    m.lit_utime = g.lit_us;
    m.done_utime = g.done_us;
    m.arrival_to_light_s = g.lit_us && g.arrival_us ? double(g.lit_us - g.arrival_us) * 1e-6 : 0.0;
    m.compute_s = g.lit_us ? g.compute_s : 0.0;
    m.relocalize_s = g.relocalize_s;
    m.render_s = g.render_s;
    m.lit_s = g.lit_us && g.done_us > g.lit_us ? double(g.done_us - g.lit_us) * 1e-6 : 0.0;
    m.reloc_rms = g.reloc_rms;
    m.reloc_inlier_ratio = g.reloc_inlier_ratio;
    m.reloc_planes_matched = g.reloc_planes_matched;
    m.reloc_planes_detected = g.reloc_planes_detected;
    m.reloc_distance_mean = g.reloc_distance_mean;
    m.reloc_distance_max = g.reloc_distance_max;
    if (g.outcome == G::OUTCOME_PROJECTED) ++projected;
    s.goals.push_back(std::move(m));
  }
  s.num_goals = static_cast<int32_t>(s.goals.size());
  s.restarts = restarts_;
  s.goals_projected = projected;
  s.outcome = outcome >= 0 ? static_cast<int8_t>(outcome)
                           : (projected == s.num_goals ? S::OUTCOME_COMPLETE : S::OUTCOME_PARTIAL);
  active_ = false;
  current_ = -1;
  queue_.clear();
  return s;
}

namespace {

constexpr const char* kRunMagic = "bimprojd-run 1";

// Strings are written as <bytes>:<bytes of text> so that reasons may hold any character.
void put_str(std::ostringstream& o, const std::string& v) { o << v.size() << ':' << v; }

bool get_str(std::istringstream& in, std::string* v) {
  size_t n = 0;
  char colon = 0;
  in >> std::ws;
  if (!(in >> n) || !in.get(colon) || colon != ':' || n > (1u << 20)) return false;
  v->assign(n, '\0');
  return n == 0 || static_cast<bool>(in.read(v->data(), static_cast<std::streamsize>(n)));
}

template <class T>
bool get_num(std::istringstream& in, T* v) {
  return static_cast<bool>(in >> *v);
}

}  // namespace

std::string RunBook::serialize() const {
  std::ostringstream o;
  o.precision(17);
  o << kRunMagic << "\nrun " << run_id_ << ' ' << start_us_ << ' ' << aligned_us_ << ' ' << (retry_pass_ ? 1 : 0) << ' '
    << current_ << ' ' << restarts_ << ' ';
  put_str(o, plan_id_);
  o << "\nqueue " << queue_.size();
  for (int q : queue_) o << ' ' << q;
  o << "\ngoals " << goals_.size() << '\n';
  for (const RunGoal& g : goals_) {
    o << "goal " << int(g.outcome) << ' ' << g.attempts << ' ' << g.goto_us << ' ' << g.arrival_us << ' '
      << g.relocalized_us << ' ' << g.lit_us << ' ' << g.done_us << ' ' << g.compute_s << ' ' << g.relocalize_s << ' '
      << g.render_s << ' ' << g.reloc_rms << ' ' << g.reloc_inlier_ratio << ' ' << g.reloc_distance_mean << ' '
      << g.reloc_distance_max << ' ' << g.reloc_planes_matched << ' ' << g.reloc_planes_detected << ' ';
    put_str(o, g.id);
    o << ' ';
    put_str(o, g.reason);
    o << '\n';
  }
  o << "end\n";
  return o.str();
}

bool RunBook::parse(const std::string& text, RunBook* out, std::string* error) {
  std::istringstream in(text);
  std::string line, key;
  auto bad = [&](const std::string& why) {
    *error = why;
    return false;
  };
  if (!std::getline(in, line) || line != kRunMagic) return bad("not a bimprojd run file");
  RunBook b;
  int retry = 0;
  if (!(in >> key) || key != "run" || !get_num(in, &b.run_id_) || !get_num(in, &b.start_us_) ||
      !get_num(in, &b.aligned_us_) || !get_num(in, &retry) || !get_num(in, &b.current_) || !get_num(in, &b.restarts_) ||
      !get_str(in, &b.plan_id_))
    return bad("bad run line");
  b.retry_pass_ = retry != 0;
  size_t nq = 0, ng = 0;
  if (!(in >> key) || key != "queue" || !get_num(in, &nq) || nq > 100000) return bad("bad queue line");
  std::vector<int> q(nq);
  for (int& x : q)
    if (!get_num(in, &x)) return bad("queue needs " + std::to_string(nq) + " indices");
  if (!(in >> key) || key != "goals" || !get_num(in, &ng) || ng > 100000) return bad("bad goals line");
  for (size_t i = 0; i < ng; ++i) {
    RunGoal g;
    int outcome = 0;
    if (!(in >> key) || key != "goal" || !get_num(in, &outcome) || !get_num(in, &g.attempts) ||
        !get_num(in, &g.goto_us) || !get_num(in, &g.arrival_us) || !get_num(in, &g.relocalized_us) ||
        !get_num(in, &g.lit_us) || !get_num(in, &g.done_us) || !get_num(in, &g.compute_s) ||
        !get_num(in, &g.relocalize_s) || !get_num(in, &g.render_s) || !get_num(in, &g.reloc_rms) ||
        !get_num(in, &g.reloc_inlier_ratio) || !get_num(in, &g.reloc_distance_mean) ||
        !get_num(in, &g.reloc_distance_max) || !get_num(in, &g.reloc_planes_matched) ||
        !get_num(in, &g.reloc_planes_detected) || !get_str(in, &g.id) || !get_str(in, &g.reason))
      return bad("bad goal line " + std::to_string(i + 1));
    if (outcome < G::OUTCOME_PROJECTED || outcome > G::OUTCOME_NOT_RUN || g.attempts < 0 || g.id.empty())
      return bad("goal " + std::to_string(i + 1) + " out of range");
    g.outcome = static_cast<int8_t>(outcome);
    b.goals_.push_back(std::move(g));
  }
  if (!(in >> key) || key != "end") return bad("truncated (no end line)");
  for (int x : q)
    if (x < 0 || static_cast<size_t>(x) >= ng) return bad("queue index out of range");
  if (b.current_ < -1 || b.current_ >= static_cast<int>(ng) || b.plan_id_.empty() || b.restarts_ < 0)
    return bad("run line out of range");
  b.queue_.assign(q.begin(), q.end());
  b.active_ = true;
  *out = std::move(b);
  return true;
}

std::string RunBook::interrupted_goal() const {
  return current_ < 0 ? std::string() : goals_[static_cast<size_t>(current_)].id;
}

void RunBook::resume() {
  active_ = true;
  ++restarts_;
  if (current_ < 0) return;
  RunGoal& g = goals_[static_cast<size_t>(current_)];
  const int attempts = g.attempts > 0 ? g.attempts - 1 : 0;
  const std::string id = g.id;
  g = RunGoal{};
  g.id = id;
  g.attempts = attempts;
  // Only a failed goal is attempted twice: one cut on its retry is failed until the retry ends.
  if (attempts > 0) {
    g.outcome = G::OUTCOME_FAILED;
    g.reason = "retry cut short by a restart";
  }
  queue_.push_front(current_);
  current_ = -1;
}

}  // namespace bimprojd
