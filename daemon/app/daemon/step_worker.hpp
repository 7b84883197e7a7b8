// One background thread that solves one job at a time (a window or a camera step of the online
// aligner), so that the daemon's loop never waits for one. When a solution is ready it sends an
// empty message to `wake_endpoint` (an inproc PULL the loop polls), so the loop applies it at once.
#pragma once

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <zmq.hpp>

namespace mvalign::daemon {

template <class Job, class Solution>
class StepWorker {
 public:
  using Solve = Solution (*)(const Job&);
  StepWorker(zmq::context_t& ctx, std::string wake_endpoint, Solve solve)
      : thread_([this, &ctx, wake = std::move(wake_endpoint), solve] { serve(ctx, wake, solve); }) {}
  StepWorker(const StepWorker&) = delete;
  StepWorker& operator=(const StepWorker&) = delete;
  ~StepWorker() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      quit_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }

  // The loop's side (one thread): a job handed out and its solution not yet taken.
  bool busy() const { return outstanding_; }
  void submit(Job job) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job_ = std::move(job);
    }
    outstanding_ = true;
    wake_.notify_one();
  }
  // The solution, if ready, and how long its solve took [ms].
  std::optional<Solution> take(double* solve_ms = nullptr) {
    std::lock_guard<std::mutex> lock(mutex_);
    std::optional<Solution> s = std::move(solution_);
    solution_.reset();
    if (s) {
      outstanding_ = false;
      if (solve_ms) *solve_ms = solve_ms_;
    }
    return s;
  }

 private:
  void serve(zmq::context_t& ctx, const std::string& wake_endpoint, Solve solve) {
    zmq::socket_t done(ctx, zmq::socket_type::push);
    done.set(zmq::sockopt::linger, 0);
    done.connect(wake_endpoint);
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wake_.wait(lock, [this] { return quit_ || job_.has_value(); });
      if (quit_) return;
      const Job job = std::move(*job_);
      job_.reset();
      lock.unlock();
      const auto t0 = std::chrono::steady_clock::now();
      Solution solution = solve(job);
      const std::chrono::duration<double, std::milli> took = std::chrono::steady_clock::now() - t0;
      lock.lock();
      solution_ = std::move(solution);
      solve_ms_ = took.count();
      done.send(zmq::message_t(), zmq::send_flags::dontwait);  // a full pipe means the loop is awake anyway
    }
  }

  std::mutex mutex_;  // guards job_, solution_, solve_ms_, quit_
  std::condition_variable wake_;
  std::optional<Job> job_;
  std::optional<Solution> solution_;
  double solve_ms_ = 0;
  bool quit_ = false;
  bool outstanding_ = false;  // the loop's thread only
  std::thread thread_;        // last: starts once the members above exist
};

}  // namespace mvalign::daemon
