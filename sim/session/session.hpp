// A synthetic session: a mocap performer, a video performer (the same performance, another take,
// or another person), a camera, the video clock and a detector, with the ground truth of every
// video frame (the true mocap time, the camera, the true 2D joints). Paper section 1 and 4 name
// the three pairings.
#pragma once

#include <optional>
#include <string_view>
#include <vector>

#include "core/status.hpp"
#include "sim/camera/camera_rig.hpp"
#include "sim/camera/observe.hpp"
#include "sim/performer/taiji_performer.hpp"
#include "sim/session/video_clock.hpp"

namespace mvalign::sim {

enum class Pairing { kSimultaneous, kIntraSubject, kInterSubject };
std::string_view pairing_name(Pairing p);                    // "simultaneous", "intra", "inter"
std::optional<Pairing> pairing_from_name(std::string_view name);

struct SessionOptions {
  Pairing pairing = Pairing::kSimultaneous;
  TaijiOptions mocap;                   // the reference performer
  // Or recorded performances: mocap files (C3D, BVH, TRC, CSV) chained as one routine, for the
  // mocap performer and (other pairings) the video performer, the same clips in the same order.
  std::vector<std::string> mocap_files, video_files;
  std::optional<TaijiOptions> video;    // the video performer; by default derived from the pairing
  Mistake mistake = Mistake::kNone;     // made by the mocap performer (paper Fig. 6) ...
  bool mistake_by_video = false;        // ... or by the video performer
  int mistake_form = 10;                // cloud hands
  CameraRigOptions camera;
  VideoClockOptions clock;
  std::optional<double> video_start_s;  // default: 3 s into the mocap (simultaneous), 1 s otherwise
  // Simultaneous only: the mocap system started this long after the video's first frame [s]
  // (its file begins then; earlier video frames show moments it did not record).
  double mocap_start_s = 0;
  DetectorModel detector = DetectorModel::cpm_like();
  // Simultaneous only: a sync box timestamps every camera exposure (channel 0, its counter the
  // frame number the detector's frames carry) and every mocap frame (channel 1, counter = frame
  // number) on a clock of its own (offset and drift against both).
  bool sync_box = false;
  std::uint32_t seed = 1;
  Status check() const;
};

// The video performer a pairing implies when none is given.
TaijiOptions video_performer_for(const SessionOptions& options);

struct Session {
  SessionOptions options;
  Performance mocap;                    // what the mocap system recorded
  Performance video;                    // who the camera saw (equal to `mocap` when simultaneous)
  CameraRig rig;
  std::vector<DeliveredFrame> frames;   // video frames as delivered
  std::vector<double> true_mocap_time_s;  // per delivered frame: the mocap moment it shows [s]
  std::vector<CameraCalibration> camera_per_frame;
  Observation seen;                     // detections and true 2D joints, one row per delivered frame
  double video_stature_m = 1.70;        // sizes the body's capsules (detector visibility, rendering)
  double mocap_from_s = 0;              // the mocap file's first frame on the performance's timeline (mocap_start_s) [s]
};

Result<Session> synthesize_session(const SessionOptions& options);
// The camera, clock and detector part: `session` has its options and performances.
Result<Session> observe_performances(Session session, double video_stature_m);

}  // namespace mvalign::sim
