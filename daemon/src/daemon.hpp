// SPDX-License-Identifier: Apache-2.0
// bimprojd's service: one poll() loop over LCM, timers, signals and the hardware fds,
// the state machine of lcmtypes/status_t.lcm, and the projector gate (DESIGN.md §4, §5).
//
// One object holds the service's state; its methods are split by concern: daemon.cpp (start),
// daemon_loop.cpp (the poll loop), daemon_inputs.cpp (messages in), daemon_commands.cpp (verbs),
// daemon_run.cpp (the autonomous run), daemon_jobs.cpp (alignment, exploration, re-localisation on
// the worker), daemon_state.cpp (transitions, motion, the static scan, T_bim_map),
// daemon_outputs.cpp (gate, frames, messages out), daemon_check.cpp (the camera check). The parts
// with logic of their own that needs none of that state are their own units: commands.hpp (the
// command rules), publisher.hpp (wire messages), scan_sequence.hpp, loop_fds.hpp, state.hpp.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include <bimproj/command_t.hpp>
#include <bimproj/plan_t.hpp>
#include <bimproj/channels.hpp>
#include <lcm/lcm-cpp.hpp>

#include "auth.hpp"
#include "backends.hpp"
#include "commands.hpp"
#include "config.hpp"
#include "gate.hpp"
#include "frame_check.hpp"
#include "input_queue.hpp"
#include "refinement.hpp"
#include "layout.hpp"
#include "localizer.hpp"
#include "log_throttle.hpp"
#include "loop_fds.hpp"
#include "odometry_track.hpp"
#include "publisher.hpp"
#include "run.hpp"
#include "scan_sequence.hpp"
#include "state.hpp"
#include "worker.hpp"
#include "disambiguate.hpp"
#include "explore.hpp"
#include "zone.hpp"
#include "state_store.hpp"
#include "wire_check.hpp"

namespace bimprojd {

class Daemon {
 public:
  Daemon(const Config& config, std::unique_ptr<Localizer> localizer);
  ~Daemon();
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  /// Keys, GPIO (dark), display, LCM, saved state, subscriptions. False with a message.
  bool start(const std::string& key_file, std::string* error);
  /// Runs until SIGTERM/SIGINT; returns the process exit code.
  int run();

 private:
  // The loop (daemon_loop.cpp): one poll() over every fd, then each part in a fixed order.
  // False when poll() itself fails (the loop ends as on SIGTERM).
  bool loop_once();
  void on_signals();
  void serve_devices(bool gpio_readable, bool camera_readable);
  // Dark first, then systemd and the bus are told; a running job's result is dropped.
  void shut_down();

  // The LCM handler of every subscription: copies the message into inbox_ (input_queue.hpp),
  // shedding the oldest waiting sweep when too many wait; handle_inputs() then gives the queued
  // messages to the handlers below in arrival order, at most one sweep per loop iteration.
  void enqueue(const lcm::ReceiveBuffer* rb, const std::string& channel);
  // Moves what the LCM socket holds into inbox_ without blocking (the handlers only enqueue).
  void read_bus();
  void handle_inputs();
  void count_shed_scan(const std::vector<uint8_t>* bytes, const char* rule);
  // message handlers (raw: checked before the generated decoders run)
  void on_lidar(const lcm::ReceiveBuffer* rb, const std::string& channel);
  void on_odometry(const lcm::ReceiveBuffer* rb, const std::string& channel);
  void on_site_map(const lcm::ReceiveBuffer* rb, const std::string& channel);
  void on_plan(const lcm::ReceiveBuffer* rb, const std::string& channel);
  void on_command(const lcm::ReceiveBuffer* rb, const std::string& channel);

  // The command handler (daemon_commands.cpp): the rules of commands.hpp decide, the cmd_*
  // below carry out what they let through.
  void handle_command(const bimproj::command_t& cmd);
  bool run_verb(Verb verb, const bimproj::command_t& cmd, const std::string& goal, std::string* why);
  CommandFacts command_facts() const;
  void publish_ack(const bimproj::command_t& cmd, int8_t result, const std::string& reason, int64_t run_id);
  bool cmd_align(const std::vector<std::string>& args, std::string* why);
  // One alignment attempt on the worker thread (`trigger` is alignment_t.TRIGGER_*);
  // finish_alignment() publishes ALIGNMENT and takes T_bim_map when it is trustworthy.
  // Holds the attempt to the work zone (zone.hpp); false + why when the zone cannot be built.
  bool start_alignment(int8_t trigger, std::string* why);
  void finish_alignment();
  void finish_relocalize();
  void on_job_done();
  // While a job owns the localizer, its inputs wait here (replayed in order when it ends).
  void defer_input(bool scan, int64_t utime, const std::vector<float>* pts, const std::vector<int32_t>* toff,
                   const double T[16]);
  void maybe_auto_align();
  void publish_alignment(const AlignmentResult& r, int8_t trigger, bool accepted);
  void local_map_problem(const std::string& problem);
  bool cmd_goto(const std::string& goal_id, std::string* why);
  bool cmd_project(std::string* why);
  void cmd_stop();
  bool cmd_relocalize(std::string* why);
  void cmd_reset();

  // The autonomous run (run.hpp): started by `run`, advanced by step_run() on every loop
  // iteration in message time, ended by the last goal, stop / blank / reset, or a lost alignment.
  bool cmd_run(int64_t run_id, std::string* why);
  bool cmd_next(std::string* why);
  void step_run();
  void end_goal(int8_t outcome, const std::string& reason);
  void end_run(int outcome, const std::string& reason);
  /// Keeps the run book on disk while a run is on, removes it when none is (a warning if the
  /// disk refuses: the run goes on, only its resumption after a crash is lost).
  void save_run();
  /// A run interrupted by a restart: resumed when its plan arrives again, ended (summary
  /// published) when another plan arrives or the operator stops it.
  void resolve_pending_run(const std::string& why_not);

  void step_motion();  // arrival, motion while projecting
  void collect_static_sweep(int64_t utime, const std::vector<float>& pts, const std::vector<int32_t>& toff);
  void try_relocalize();
  void publish_relocalization(const RelocResult& r, double collect_s, bool accepted);
  void set_state(State s, const std::string& why);
  void set_error(const std::string& e);
  void reject(const std::string& channel, const std::string& why);
  void log_rejection(const std::string& what);
  // Where a T_bim_map comes from: only a fresh one is worth saving (the saved one is on disk).
  enum class AlignmentSource { kSaved, kAligned, kRelocalized };
  void accept_alignment(const double T_bim_map[16], double score, double runner_up, int planes_detected,
                        int planes_matched, AlignmentSource source);
  void drop_alignment(const std::string& why);
  State resting_state() const;  // where stop/blank/faults return to

  void update_gate();
  // The frame for the current projector pose: renders when the pose (or the goal's items)
  // changed since the last frame. False (and last_error set) when none can be had.
  bool frame_for_current_pose();
  void current_T_bim_projector(double out[16]) const;
  void show_frame();
  // The closed-loop camera check (docs/camera-check.md): once a camera frame newer than a lit
  // frame is there, check it on the worker; finish_check() publishes LAYOUT_CHECK, keeps the
  // worst error for STATUS and blanks the items that failed.
  void maybe_check();
  void finish_check();
  void publish_status();
  void publish_nav_goal(bool cancel);
  bool stationary() const;
  void T_bim_base(double out[16]) const;

  Config cfg_;
  bimproj::channels::Set ch_;  // this robot's channel names (lcm.robot_id)
  InputLimits limits_;
  std::unique_ptr<Localizer> loc_;
  std::unique_ptr<lcm::LCM> lcm_;
  std::unique_ptr<Publisher> out_;  // every message the daemon sends (publisher.hpp); frames go through display_
  std::unique_ptr<Display> display_;
  std::unique_ptr<Gpio> gpio_;
  std::unique_ptr<Camera> camera_;
  bool camera_seen_ = false;  // the first camera frame was logged
  KeyStore keys_;
  std::unique_ptr<CommandAuthenticator> auth_;
  ProjectorGate gate_;
  StateStore store_;
  double T_base_projector_[16];
  double T_base_lidar_[16];  // robot.T_base_lidar, for exploration's free space

  LoopFds fds_;  // signals and timers (loop_fds.hpp)
  bool stop_ = false;

  State state_ = State::kIdle;
  std::string last_error_;
  int64_t msgs_received_ = 0, msgs_dropped_ = 0, msgs_rejected_ = 0, cmds_rejected_auth_ = 0;
  int64_t points_dropped_ = 0;
  // Load shedding (input_queue.hpp): sweeps shed by the inbox's or the job deferral's rule
  // (STATUS.scans_shed; also in msgs_dropped); scan_seq_ counts the sweeps lost before the
  // daemon from the sensor's seq, without those shed unread here (scan_sequence.hpp).
  InputQueue inbox_{4};  // re-made with input.max_queued_scans at start
  int64_t scans_shed_ = 0;
  LogThrottle shed_log_{5'000'000};  // the load-shedding line: every 5 s at most (monotonic)
  ScanSequence scan_seq_;
  LogThrottle seq_jump_log_{1'000'000};    // "lidar seq jumped": one line per second (monotonic)
  LogThrottle rejections_log_{1'000'000};  // every rejection of bus input: one line per second (monotonic)

  int64_t now_us_ = 0;  // message time: newest odometry/scan utime
  OdometryTrack odom_;  // the newest accepted odometry, speeds and deskew history (odometry_track.hpp)

  bimproj_site_map* site_map_ = nullptr;
  std::string site_id_;  // of the received site map, or of the saved alignment
  bool have_plan_ = false;
  bimproj::plan_t plan_;

  bool aligned_ = false;
  double T_bim_map_[16];
  double align_score_ = 0, align_runner_up_ = 0;
  int64_t align_attempts_ = 0;
  bool auto_tried_ = false;
  int64_t auto_tried_us_ = 0;  // message time of the last automatic attempt
  // Exploration while MAPPING with too little coverage (explore.hpp): its goals go out as
  // NAV_GOAL in MAPPING; step_explore() runs on each pose.
  void step_explore();
  // An operator's stop keeps exploration off until `align` or `reset`; any other end lets it resume.
  enum class ExploreEnd { kMayResume, kOperatorStop };
  void end_explore(const std::string& why, ExploreEnd how);
  void send_map_goal(const Explorer::Goal& g);  // NAV_GOAL of exploration and disambiguation
  void cancel_map_goal();
  Explorer explorer_{ExploreLimits{}};
  // Active disambiguation after an ambiguous attempt (disambiguate.hpp; issue 12 point 4): its
  // goals go out as NAV_GOAL in MAPPING like exploration's. One hook per event, all below
  // step_disambiguate() in daemon_disambiguate.cpp.
  void step_disambiguate();
  void disambiguate_verdict(AlignmentResult* r);
  std::string remaining_hypotheses() const;    // describe_hypotheses of the held ones, by plan region
  bool vet_claim_or_hold(AlignmentResult* r);  // the claim guard's vet; false: held back as ambiguous
  void end_disambiguate(const std::string& why, ExploreEnd how);
  Disambiguator disamb_{DisambiguateLimits{}, ExploreLimits{}};
  int64_t lacking_since_us_ = 0;          // message time the coverage was first seen lacking in this MAPPING (0 = not)
  AlignHint hint_;                        // the operator's `align near=...`, kept until an alignment is accepted
  std::string job_zone_text_;             // the zone the running attempt is held to ("" = whole site)
  std::string guard_zone_text_;           // ... and the one the claim guard's last ambiguous attempt was held to
  Coverage coverage_;                     // newest coverage check (STATUS.coverage) ...
  int64_t coverage_us_ = 0;               // ... at this message time (0 = never)
  LogThrottle coverage_log_{30'000'000};  // "waiting on coverage": the first wait, then every 30 s (message time)
  int32_t planes_detected_ = 0, planes_matched_ = 0;

  std::string goal_id_;
  double goal_map_x_ = 0, goal_map_y_ = 0, goal_map_yaw_ = 0, goal_map_z_ = 0;
  double goal_pitch_ = 0;  ///< body pitch of the goal (plan goal_t.pitch) [rad]
  int64_t arrival_since_us_ = -1;

  StaticScan static_scan_;
  int static_sweeps_ = 0;
  int64_t collect_since_us_ = 0;  // message time of the static scan's first sweep
  int64_t static_restarts_ = 0;   // collections restarted by motion
  int64_t reloc_attempts_ = 0;    // since start (RELOCALIZATION.attempt)
  int64_t stand_attempts_ = 0;    // at this stand
  bool reloc_ok_ = false;
  // The odometry pose when the stand was re-localised: a pose that has since moved more than
  // reloc.max_creep_m voids it even when no odometry twist said so (a push whose one fast
  // message was lost, an odometry that jumped).
  double T_map_base_reloc_[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  bool moved_since_reloc(double* dist_m, double* angle_rad) const;
  double reloc_rmse_ = 0, reloc_inlier_ratio_ = 0;

  std::unique_ptr<LayoutRenderer> renderer_;
  bool items_tried_ = false;   // set_goal_items ran for (items_plan_, items_goal_) ...
  bool items_loaded_ = false;  // ... and succeeded
  std::string items_plan_, items_goal_;
  bool have_frame_ = false;  // frame_ was rendered for frame_T_ with the loaded items
  double frame_T_[16];
  Frame frame_;
  bool render_failed_ = false;         // the last attempt at frame_T_ failed: retry on the next pose
  LogThrottle render_log_{1'000'000};  // failed renders: one line per second (monotonic)

  bool lit_ = false;
  std::string dark_reason_;
  bool status_dirty_ = true;
  int64_t last_status_mono_us_ = 0;
  bool shutting_down_ = false;

  // The heavy perception calls run on worker_ (worker.hpp). The loop does not touch loc_ while a
  // job runs; STATUS.utime stays just before the job's start until it ends, so a peer in lockstep
  // (the sim) does not run ahead of results it has not seen (runs stay deterministic).
  Worker worker_;
  enum class Job { kNone, kAlign, kReloc, kCheck } job_ = Job::kNone;
  int64_t job_start_us_ = 0;  // message time the job's input is from
  double job_T_map_base_[16] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};  // the robot then (claim guard)
  double job_s_ = 0;                                                              // its duration [s, monotonic]
  int8_t job_trigger_ = 0;
  bool job_cmd_pending_ = false;  // an `align` command waits for this job's answer
  bimproj::command_t job_cmd_;
  AlignmentResult job_align_;
  RelocResult job_reloc_;
  StaticScan job_scan_;
  double job_prior_[16];
  std::string job_goal_;
  int64_t job_epoch_ = 0;
  int64_t reloc_epoch_ = 0;  // bumped whenever a stand's static scan starts afresh
  double job_collect_s_ = 0;
  struct Deferred {
    bool scan;
    int64_t utime;
    std::vector<float> pts;
    std::vector<int32_t> toff;
    std::array<double, 16> T;
  };
  std::deque<Deferred> deferred_;
  int64_t deferred_scans_ = 0;
  std::vector<uint8_t> deferred_site_map_;  // the newest SITE_MAP that arrived during a job

  // Camera check. The lit frames shown, oldest first, each with what it was drawn from: a
  // camera frame is checked against the one on the projector at its exposure. Kept across a
  // dark spell and a goal change: an image may arrive after the light it shows went out (the
  // sim casts for seconds of wall time while its clock, and so the odometry, stands still).
  struct LitFrame {
    int64_t utime;     // pose time it was rendered for [us]
    int64_t until_us;  // message time it was replaced or went dark; INT64_MAX = still shown
    double T[16];
    std::string goal;
    int64_t epoch;  // items_epoch_ it was drawn with
    std::shared_ptr<const std::vector<CheckOutline>> outlines;
    std::set<uint32_t> hidden;
    bool corrected;  // rendered with the projector correction C below
    double C[16];
    int64_t corr_epoch;  // corr_.epoch() it was drawn with
  };
  std::deque<LitFrame> lit_frames_;
  std::unique_ptr<FrameCheck> check_;                                // null with camera.backend none
  std::shared_ptr<const std::vector<CheckOutline>> check_outlines_;  // of the loaded goal items (set_goal_items)
  std::set<uint32_t> hidden_items_;                                  // items blanked by a failed check at this goal
  int64_t items_epoch_ = 0;                                          // bumped whenever the goal's items are (re)loaded
  int64_t cam_seen_utime_ = -1, cam_seen_seq_ = -1;                  // the newest camera frame considered
  std::string last_check_goal_;                                      // the goal and exposure of the last check started
  int64_t last_check_exposure_us_ = 0;
  bool check_none_logged_ = false, check_unusable_logged_ = false;
  double check_worst_mm_ = -1;  // STATUS.check_worst_error_mm, of check_goal_
  std::string check_goal_;
  int64_t checks_run_ = 0;
  // The check job's own copies: the loop may reload the items while it runs.
  CameraFrame job_cam_;
  double job_check_T_[16];
  int64_t job_frame_utime_ = 0;
  std::shared_ptr<const std::vector<CheckOutline>> job_outlines_;
  std::set<uint32_t> job_hidden_;
  bimproj::layout_check_t job_check_;
  bool job_check_ok_ = false;
  std::string job_check_error_;
  int64_t job_items_epoch_ = 0;
  bool job_corrected_ = false;
  double job_C_[16];
  int64_t job_corr_epoch_ = 0;
  ProjectorCorrection corr_;  // the served goal's projector correction (check.refine_apply)

  RunBook run_;
  RunBook pending_run_;  // loaded from state_dir at start; waits for its plan
  bool have_pending_run_ = false;
  enum class RunPhase { kAligning, kNextGoal, kAtGoal } run_phase_ = RunPhase::kAligning;
  double last_render_s_ = 0;  // the newest render call [s, monotonic]
};

}  // namespace bimprojd
