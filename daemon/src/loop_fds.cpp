// SPDX-License-Identifier: Apache-2.0
#include "loop_fds.hpp"

#include <signal.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace bimprojd {
namespace {

int make_timer(double period_s) {
  const int fd = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
  if (fd < 0) return -1;
  itimerspec its{};
  const int64_t ns = static_cast<int64_t>(period_s * 1e9);
  its.it_interval.tv_sec = ns / 1000000000;
  its.it_interval.tv_nsec = ns % 1000000000;
  its.it_value = its.it_interval;
  timerfd_settime(fd, 0, &its, nullptr);
  return fd;
}

}  // namespace

LoopFds::~LoopFds() {
  for (int fd : {signal_fd_, status_fd_, frame_fd_, watchdog_fd_})
    if (fd >= 0) ::close(fd);
}

bool LoopFds::open(double status_period_s, double frame_period_s, double watchdog_period_s, std::string* error) {
  sigset_t mask;
  sigemptyset(&mask);
  sigaddset(&mask, SIGTERM);
  sigaddset(&mask, SIGINT);
  sigaddset(&mask, SIGHUP);
  sigprocmask(SIG_BLOCK, &mask, nullptr);
  signal(SIGPIPE, SIG_IGN);
  signal_fd_ = signalfd(-1, &mask, SFD_NONBLOCK | SFD_CLOEXEC);
  status_fd_ = make_timer(status_period_s);
  frame_fd_ = make_timer(frame_period_s);
  if (watchdog_period_s > 0) watchdog_fd_ = make_timer(watchdog_period_s);
  if (signal_fd_ < 0 || status_fd_ < 0 || frame_fd_ < 0 || (watchdog_period_s > 0 && watchdog_fd_ < 0)) {
    *error = std::string("cannot create signal/timer fds: ") + std::strerror(errno);
    return false;
  }
  return true;
}

std::vector<uint32_t> LoopFds::read_signals() const {
  std::vector<uint32_t> out;
  signalfd_siginfo si;
  while (::read(signal_fd_, &si, sizeof si) == static_cast<ssize_t>(sizeof si)) out.push_back(si.ssi_signo);
  return out;
}

void LoopFds::drain(int fd) {
  uint64_t n;
  while (::read(fd, &n, sizeof n) > 0) {}
}

int PollSet::add(int fd) {
  if (fd < 0 || n_ >= kMax) return -1;
  fds_[n_] = {fd, POLLIN, 0};
  return n_++;
}

int PollSet::wait(int timeout_ms) { return ::poll(fds_, static_cast<nfds_t>(n_), timeout_ms); }

}  // namespace bimprojd
