// SPDX-License-Identifier: Apache-2.0
#include "worker.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <cassert>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <system_error>

namespace bimprojd {

Worker::~Worker() {
  if (thread_.joinable()) {
    {
      std::lock_guard<std::mutex> l(mu_);
      quit_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  if (efd_ >= 0) ::close(efd_);
}

bool Worker::start(std::string* error) {
  efd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (efd_ < 0) {
    *error = std::string("eventfd: ") + std::strerror(errno);
    return false;
  }
  try {
    thread_ = std::thread(&Worker::loop, this);
  } catch (const std::system_error& e) {
    *error = std::string("worker thread: ") + e.what();
    return false;
  }
  return true;
}

void Worker::submit(std::function<void()> job) {
  assert(thread_.joinable() && !busy_);
  {
    std::lock_guard<std::mutex> l(mu_);
    job_ = std::move(job);
    has_job_ = true;
    finished_ = false;
  }
  busy_ = true;
  cv_.notify_all();
}

bool Worker::collect() {
  uint64_t n;
  while (::read(efd_, &n, sizeof n) > 0) {}
  std::lock_guard<std::mutex> l(mu_);  // pairs with the worker's unlock: its writes are visible
  if (!busy_ || !finished_) return false;
  finished_ = false;
  busy_ = false;
  return true;
}

bool Worker::wait_idle() {
  if (!busy_) return false;
  {
    std::unique_lock<std::mutex> l(mu_);
    cv_.wait(l, [this] { return finished_; });
  }
  return collect();
}

void Worker::loop() {
  std::unique_lock<std::mutex> l(mu_);
  for (;;) {
    cv_.wait(l, [this] { return quit_ || has_job_; });
    if (!has_job_) return;  // quit_ with nothing left to do
    std::function<void()> job = std::move(job_);
    has_job_ = false;
    l.unlock();
    job();
    l.lock();
    finished_ = true;
    cv_.notify_all();
    const uint64_t one = 1;
    // Cannot fail: the counter holds at most a few wake-ups with one job at a time.
    (void)!::write(efd_, &one, sizeof one);
  }
}

}  // namespace bimprojd
