// mvalignd's event loop: subscribes to the input publishers, verifies and counts every buffer,
// feeds the online aligner, publishes results (every video frame), status (every period) and
// the latest preview frame, answers the control channel, and records inputs and outputs.
// One thread owns every socket; the sliding-window CTW steps and the camera refreshes run on two
// worker threads (the aligner prepares a step as data, a worker solves it, this thread applies
// it), so that they never hold up ingest, commit and publish; the aligner's schedule makes the
// results the same however long the workers take. PUB sockets drop for a slow subscriber at its high-water mark,
// so no subscriber can slow processing; nothing read from the network can crash it.
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "app/daemon/daemon_config.hpp"
#include "core/status.hpp"

namespace mvalign::daemon {

class Daemon {
 public:
  static Result<std::unique_ptr<Daemon>> create(const DaemonConfig& config);
  virtual ~Daemon() = default;
  // Runs until `stop` is set (SIGTERM), then commits what is pending, flushes the recording.
  virtual Status run(const std::atomic<bool>& stop) = 0;
};

}  // namespace mvalign::daemon
