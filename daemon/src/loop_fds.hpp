// SPDX-License-Identifier: Apache-2.0
// The service loop's own file descriptors (DESIGN.md §1: one poll() loop): the signals it stops
// on, read as a signalfd so that a signal is one more readable fd rather than an interruption
// anywhere, and its timers (STATUS period, frame period, systemd watchdog). PollSet is one
// poll() call over those and the other parts' fds (LCM, worker, GPIO, camera, display).
#pragma once

#include <poll.h>

#include <cstdint>
#include <string>
#include <vector>

namespace bimprojd {

class LoopFds {
 public:
  LoopFds() = default;
  ~LoopFds();
  LoopFds(const LoopFds&) = delete;
  LoopFds& operator=(const LoopFds&) = delete;

  /// Blocks SIGTERM, SIGINT and SIGHUP for the process (they arrive on signal_fd() instead),
  /// ignores SIGPIPE, and starts the timers; `watchdog_period_s` 0 = no watchdog timer.
  /// False with a message when an fd cannot be made.
  bool open(double status_period_s, double frame_period_s, double watchdog_period_s, std::string* error);

  int signal_fd() const { return signal_fd_; }
  int status_fd() const { return status_fd_; }
  int frame_fd() const { return frame_fd_; }
  int watchdog_fd() const { return watchdog_fd_; }  ///< -1 without a watchdog

  /// Every signal waiting on signal_fd(), in arrival order.
  std::vector<uint32_t> read_signals() const;
  /// Consumes a timer's expirations so that it is not readable again until the next one.
  static void drain(int fd);

 private:
  int signal_fd_ = -1, status_fd_ = -1, frame_fd_ = -1, watchdog_fd_ = -1;
};

/// The fds of one poll() call, each by the index add() gave it.
class PollSet {
 public:
  /// Index of `fd` in this set; -1 (never readable) for fd < 0, an optional part without an fd.
  int add(int fd);
  /// poll() for POLLIN on every fd: its result (-1 with errno on error).
  int wait(int timeout_ms);
  bool readable(int index) const { return index >= 0 && (fds_[index].revents & POLLIN); }

 private:
  static constexpr int kMax = 16;  // every fd the loop has (9 at most) with room
  pollfd fds_[kMax];
  int n_ = 0;
};

}  // namespace bimprojd
