// The episodes an evaluation still has to run, shared by its local worker
// threads and the coordinator of its remote workers (inside sail_eval).
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <vector>

#include "sail/eval/metrics.h"
#include "worker.h"

namespace sail::eval::detail {

class JobQueue {
 public:
  // `on_record` is called (under the queue's lock, one at a time) for every
  // finished episode.
  JobQueue(std::vector<Job> pending, std::function<void(const EpisodeRecord&)> on_record)
      : pending_(pending.begin(), pending.end()), on_record_(std::move(on_record)) {}

  // Blocks until a job can be taken (true) or none is left to run: all
  // finished, or a failure (false). A job taken is in flight until Done or
  // Return; while jobs are in flight elsewhere, a returned one may still come.
  bool Next(Job* job) {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return failure_ || !pending_.empty() || in_flight_ == 0; });
    return TakeLocked(job);
  }
  // Next without waiting.
  bool TryNext(Job* job) {
    const std::lock_guard<std::mutex> lock(mu_);
    return TakeLocked(job);
  }
  void Done(const EpisodeRecord& e) {
    const std::lock_guard<std::mutex> lock(mu_);
    --in_flight_;
    if (!failure_) on_record_(e);
    cv_.notify_all();
  }
  // A job that could not finish where it was taken (its worker was lost)
  // runs again, before the others.
  void Return(const Job& j) {
    const std::lock_guard<std::mutex> lock(mu_);
    --in_flight_;
    pending_.push_front(j);
    cv_.notify_all();
  }
  // The first failure ends the evaluation; Rethrow() raises it.
  void Fail(std::exception_ptr e) {
    const std::lock_guard<std::mutex> lock(mu_);
    if (!failure_) failure_ = e;
    cv_.notify_all();
  }
  bool finished() const {
    const std::lock_guard<std::mutex> lock(mu_);
    return failure_ || (pending_.empty() && in_flight_ == 0);
  }
  void Rethrow() const {
    if (failure_) std::rethrow_exception(failure_);
  }

 private:
  bool TakeLocked(Job* job) {
    if (failure_ || pending_.empty()) return false;
    *job = pending_.front();
    pending_.pop_front();
    ++in_flight_;
    return true;
  }

  mutable std::mutex mu_;
  std::condition_variable cv_;
  std::deque<Job> pending_;
  int in_flight_ = 0;
  std::exception_ptr failure_;
  std::function<void(const EpisodeRecord&)> on_record_;
};

}  // namespace sail::eval::detail
