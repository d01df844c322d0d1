// SPDX-License-Identifier: Apache-2.0
// One background thread for the daemon's heavy perception calls (alignment, re-localisation), so
// the poll loop keeps serving STATUS, the watchdog, the frames and the gate while they run (issue
// #10: an alignment at the 1M-point map cap held the loop ~0.4 s). One job at a time; its end is
// signalled on an eventfd the loop polls. The loop must not touch what a job uses until collect().
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace bimprojd {

class Worker {
 public:
  Worker() = default;
  ~Worker();  ///< waits for a running job, then joins
  Worker(const Worker&) = delete;
  Worker& operator=(const Worker&) = delete;

  /// The thread and its eventfd. False with a message.
  bool start(std::string* error);
  /// Readable (POLLIN) once the submitted job has finished.
  int fd() const { return efd_; }
  /// A job was submitted and not collected yet.
  bool busy() const { return busy_; }
  /// Runs `job` on the worker thread. Contract: started and !busy().
  void submit(std::function<void()> job);
  /// After fd() was readable: true when the job has finished (its writes are visible to the
  /// caller from here on) and the worker is free again.
  bool collect();
  /// Blocks until a running job has finished (shutdown), then collects it. True if there was one.
  bool wait_idle();

 private:
  void loop();
  std::thread thread_;
  std::mutex mu_;
  std::condition_variable cv_;
  std::function<void()> job_;
  bool has_job_ = false, finished_ = false, quit_ = false;
  bool busy_ = false;  // loop thread only
  int efd_ = -1;
};

}  // namespace bimprojd
