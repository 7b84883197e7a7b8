#include "sim/session/session.hpp"

#include <algorithm>
#include <cmath>

#include "formats/load.hpp"
#include "sim/performer/clip_chain.hpp"

namespace mvalign::sim {

std::string_view pairing_name(Pairing p) {
  switch (p) {
    case Pairing::kSimultaneous: return "simultaneous";
    case Pairing::kIntraSubject: return "intra";
    case Pairing::kInterSubject: return "inter";
  }
  return "?";
}

std::optional<Pairing> pairing_from_name(std::string_view name) {
  for (Pairing p : {Pairing::kSimultaneous, Pairing::kIntraSubject, Pairing::kInterSubject})
    if (name == pairing_name(p)) return p;
  if (name == "intra-subject") return Pairing::kIntraSubject;
  if (name == "inter-subject") return Pairing::kInterSubject;
  return std::nullopt;
}

Status SessionOptions::check() const {
  MVALIGN_RETURN_IF_ERROR(mocap.check().with_context("mocap performer"));
  if (video) MVALIGN_RETURN_IF_ERROR(video->check().with_context("video performer"));
  MVALIGN_RETURN_IF_ERROR(camera.check());
  MVALIGN_RETURN_IF_ERROR(clock.check());
  MVALIGN_RETURN_IF_ERROR(detector.check());
  if (pairing == Pairing::kSimultaneous && (video || mistake_by_video || !video_files.empty()))
    return invalid_argument("a simultaneous session has one performance: no separate video performer or video mistake");
  if (mocap_start_s != 0 && pairing != Pairing::kSimultaneous) return invalid_argument("--mocap-start needs a simultaneous session");
  if (!(mocap_start_s >= 0)) return invalid_argument("--mocap-start must be >= 0 s");
  if (sync_box && pairing != Pairing::kSimultaneous) return invalid_argument("a sync box needs a simultaneous session (camera and mocap recording together)");
  if (!mocap_files.empty() && mistake != Mistake::kNone) return invalid_argument("mistakes are made in the Taiji score, not in mocap files");
  if (!mocap_files.empty() && pairing != Pairing::kSimultaneous && video_files.size() != mocap_files.size())
    return invalid_argument("with mocap files, another pairing needs as many video performer files (the same clips, in order)");
  return Status::ok();
}

TaijiOptions video_performer_for(const SessionOptions& o) {
  TaijiOptions v = o.mocap;
  switch (o.pairing) {
    case Pairing::kSimultaneous:
      break;
    case Pairing::kIntraSubject:  // the same person, another take: own tempo curve and small pose changes
      v.seed = o.mocap.seed + 1000;
      v.tempo = o.mocap.tempo * 1.04;
      break;
    case Pairing::kInterSubject:  // another person: smaller, a beginner, faster
      v.seed = o.mocap.seed + 2000;
      v.body.stature_m = o.mocap.body.stature_m * 0.94;
      v.body.leg_ratio = 0.97;
      v.body.arm_ratio = 1.03;
      v.body.shoulder_ratio = 0.95;
      v.body.hip_ratio = 1.06;
      v.amplitude = std::max(0.3, o.mocap.amplitude * 0.7);
      v.tempo = o.mocap.tempo * 1.1;
      v.pose_variation = 1.0;
      break;
  }
  v.mistake = Mistake::kNone;
  return v;
}

namespace {

Result<Performance> from_files(const std::vector<std::string>& files) {
  std::vector<MocapSequence> clips;
  for (const std::string& f : files) {
    Result<MocapSequence> m = load_mocap(f);
    if (!m) return m.status();
    clips.push_back(std::move(*m));
  }
  return chain_clips(clips);
}

// The recording of a mocap system that started at frame `first` of the performance.
MocapSequence mocap_from(const MocapSequence& m, int first) {
  MocapSequence out = m;
  out.resize(m.frame_count - first);
  const auto begin = static_cast<std::ptrdiff_t>(MocapSequence::at(first, Joint::kHead) - static_cast<std::size_t>(index(Joint::kHead)));
  std::copy(m.joint_in_world_m.begin() + begin, m.joint_in_world_m.end(), out.joint_in_world_m.begin());
  std::copy(m.valid.begin() + begin, m.valid.end(), out.valid.begin());
  return out;
}

}  // namespace

Result<Session> synthesize_session(const SessionOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  Session s;
  s.options = o;
  if (!o.mocap_files.empty()) {
    Result<Performance> mocap = from_files(o.mocap_files);
    if (!mocap) return mocap.status().with_context("mocap performer");
    s.mocap = std::move(*mocap);
    if (o.pairing == Pairing::kSimultaneous) {
      s.video = s.mocap;
    } else {
      Result<Performance> video = from_files(o.video_files);
      if (!video) return video.status().with_context("video performer");
      s.video = std::move(*video);
    }
    return observe_performances(std::move(s), 1.7);
  }
  TaijiOptions mocap_options = o.mocap;
  mocap_options.mistake = o.mistake_by_video ? Mistake::kNone : o.mistake;
  mocap_options.mistake_form = o.mistake_form;
  Result<Performance> mocap = perform_taiji(mocap_options);
  if (!mocap) return mocap.status().with_context("mocap performer");
  s.mocap = std::move(*mocap);
  if (o.pairing == Pairing::kSimultaneous) {
    s.video = s.mocap;
  } else {
    TaijiOptions video_options = o.video ? *o.video : video_performer_for(o);
    video_options.mistake = o.mistake_by_video ? o.mistake : Mistake::kNone;
    video_options.mistake_form = o.mistake_form;
    Result<Performance> video = perform_taiji(video_options);
    if (!video) return video.status().with_context("video performer");
    s.video = std::move(*video);
  }
  const double stature = (o.pairing == Pairing::kSimultaneous ? o.mocap : (o.video ? *o.video : video_performer_for(o))).body.stature_m;
  return observe_performances(std::move(s), stature);
}

Result<Session> observe_performances(Session s, double stature) {
  const SessionOptions& o = s.options;
  s.video_stature_m = stature;
  Result<CameraRig> rig = frame_performance(s.video.mocap, o.camera);
  if (!rig) return rig.status();
  s.rig = *rig;

  VideoClockOptions clock = o.clock;
  clock.start_s = o.video_start_s.value_or(o.pairing == Pairing::kSimultaneous ? 3.0 : 1.0);
  const double end_s = s.video.mocap.duration_s() - 1.0;
  if (clock.start_s >= end_s) return invalid_argument("the video starts after the performance ends");
  s.frames = deliver_frames(clock, end_s, o.seed * 7919u + 1);
  // The mocap's first frame: the first whole frame from mocap_start_s after the video's first
  // (a file's rate may be 30.0003 Hz: 1 / 0.033333 s), and its time on the performance's timeline.
  double mocap_from_s = 0;
  if (o.mocap_start_s > 0) {
    const MocapSequence& m = s.mocap.mocap;
    const int first = static_cast<int>(std::ceil((clock.start_s + o.mocap_start_s) * m.rate_hz - 1e-3));
    mocap_from_s = first / m.rate_hz;
    if (mocap_from_s >= end_s - 1) return invalid_argument("the mocap starts after the video ends");
    s.mocap.mocap = mocap_from(m, first);
  }
  s.mocap_from_s = mocap_from_s;

  std::vector<FrameScene> scenes(s.frames.size());
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    const double t = s.frames[i].true_time_s;
    joints_at(s.video.mocap, t, &scenes[i].joint_in_world);
    scenes[i].camera = s.rig.at(t - clock.start_s);
    s.true_mocap_time_s.push_back(o.pairing == Pairing::kSimultaneous ? t - mocap_from_s : matching_time(s.video, t, s.mocap));
  }
  s.seen = observe_scenes(scenes, clock.rate_hz, stature, o.detector, o.seed * 104729u + 3);
  for (std::size_t i = 0; i < s.frames.size(); ++i) {
    s.seen.detected.frame_index[i] = s.seen.truth.frame_index[i] = s.frames[i].index;
    s.camera_per_frame.push_back(scenes[i].camera);
  }
  for (KeypointSequence* k : {&s.seen.detected, &s.seen.truth}) {
    k->source.path = "mvalign-sim " + std::string(pairing_name(o.pairing)) + " seed " + std::to_string(o.seed);
    k->source.format = "synthetic";
  }
  return s;
}

}  // namespace mvalign::sim
