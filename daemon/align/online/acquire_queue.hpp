// The live aligner's acquisitions waiting to be solved, in the order they were scheduled; the
// first may be handed to the caller (a worker) and is kept until its answer is applied, so that
// the end of input can solve it here.
#pragma once

#include <deque>
#include <optional>

#include "align/online/online_jobs.hpp"

namespace mvalign {

class AcquireQueue {
 public:
  void push(AcquireJob job) { jobs_.push_back(std::move(job)); }
  bool empty() const { return jobs_.empty(); }
  bool handed() const { return handed_; }
  const AcquireJob& front() const { return jobs_.front(); }
  // The first job for the caller (a copy), once.
  std::optional<AcquireJob> hand_out() {
    if (jobs_.empty() || handed_) return std::nullopt;
    handed_ = true;
    return jobs_.front();
  }
  // Whether `solution` answers the first job (else it is stale); if so, that job, taken out.
  std::optional<AcquireJob> take(const AcquireSolution& solution, std::uint64_t epoch) {
    if (jobs_.empty() || solution.epoch != epoch || solution.at != jobs_.front().at) return std::nullopt;
    AcquireJob job = std::move(jobs_.front());
    jobs_.pop_front();
    handed_ = false;
    return job;
  }
  void recall() { handed_ = false; }  // the end of input: whatever a worker holds is solved here
  void clear() { jobs_.clear(), handed_ = false; }

 private:
  std::deque<AcquireJob> jobs_;
  bool handed_ = false;
};

}  // namespace mvalign
