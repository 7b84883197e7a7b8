#include "sim/app/synth_command.hpp"

#include <chrono>
#include <cstdio>

#include "sim/session/session_files.hpp"

namespace mvalign::sim {

SessionOptions session_options_from(Args* a) {
  SessionOptions o;
  if (const std::string* p = a->get("pairing")) {
    if (auto pairing = pairing_from_name(*p)) o.pairing = *pairing;
    else a->error = "--pairing " + *p + ": expected simultaneous, intra or inter";
  }
  if (const std::string* m = a->get("mistake")) {
    if (*m == "repeat") o.mistake = Mistake::kRepeat;
    else if (*m == "skip") o.mistake = Mistake::kSkip;
    else if (*m != "none") a->error = "--mistake " + *m + ": expected none, repeat or skip";
  }
  if (const std::string* by = a->get("mistake-by")) {
    if (*by == "video") o.mistake_by_video = true;
    else if (*by != "mocap") a->error = "--mistake-by " + *by + ": expected mocap or video";
  }
  if (const std::string* d = a->get("detector")) {
    if (*d == "simple") o.detector = DetectorModel::simple();
    else if (*d != "cpm") a->error = "--detector " + *d + ": expected cpm or simple";
  }
  auto files = [](const std::string& list) {
    std::vector<std::string> out;
    std::size_t begin = 0;
    while (begin <= list.size()) {
      const std::size_t end = std::min(list.find(',', begin), list.size());
      if (end > begin) out.push_back(list.substr(begin, end - begin));
      begin = end + 1;
    }
    return out;
  };
  if (const std::string* f = a->get("mocap")) o.mocap_files = files(*f);
  if (const std::string* f = a->get("video-mocap")) o.video_files = files(*f);
  if (auto v = a->number("duration", 10, 3600)) o.mocap.duration_s = *v;
  if (auto v = a->integer("repeat", 1, 100)) o.mocap.repetitions = static_cast<int>(*v);
  if (auto v = a->number("fps", 1, 1000)) o.clock.rate_hz = *v;
  if (auto v = a->integer("seed", 0, 0xffffffffLL)) o.seed = o.mocap.seed = static_cast<std::uint32_t>(*v);
  if (auto v = a->integer("width", 64, 16384)) o.camera.width_px = static_cast<int>(*v);
  if (auto v = a->integer("height", 64, 16384)) o.camera.height_px = static_cast<int>(*v);
  if (auto v = a->number("focal", 50, 100000)) o.camera.focal_px = *v;
  if (auto v = a->number("azimuth", -360, 360)) o.camera.azimuth_deg = *v;
  if (auto v = a->number("pan", -89, 89)) o.camera.pan_deg = *v;
  if (auto v = a->number("zoom", 0, 0.49)) o.camera.zoom = *v;
  if (auto v = a->number("bump-at", 0, 36000)) o.camera.bump_at_s = *v;
  if (auto v = a->number("bump-deg", -180, 180)) o.camera.bump_deg = *v;
  if (auto v = a->number("drift-ppm", -9999, 9999)) o.clock.drift_ppm = *v;
  if (auto v = a->number("jitter-ms", 0, 100)) o.clock.jitter_s = *v / 1000;
  if (auto v = a->number("drop", 0, 0.49)) o.clock.drop_probability = *v;
  if (auto v = a->number("duplicate", 0, 0.49)) o.clock.duplicate_probability = *v;
  if (auto v = a->number("video-start", 0, 3600)) o.video_start_s = *v;
  if (auto v = a->number("mocap-start", 0, 3600)) o.mocap_start_s = *v;
  if (auto v = a->number("amplitude", 0.3, 1.3)) o.mocap.amplitude = *v;
  if (auto v = a->number("stature", 0.8, 2.4)) o.mocap.body.stature_m = *v;
  if (auto v = a->number("tempo", 0.25, 4)) o.mocap.tempo = *v;
  if (auto v = a->number("tempo-variation", 0, 0.8)) o.mocap.tempo_variation = *v;
  return o;
}

int run_synth(const std::vector<std::string>& argv) {
  std::vector<std::string> names = kSessionOptionNames;
  names.push_back("out");
  Args a = parse_args(argv, names, {"video", "no-openpose", "no-recording", "video-in-recording", "sync-box"});
  SessionOptions o = session_options_from(&a);
  o.sync_box = a.has("sync-box");
  const bool help = a.has("help");
  if (help || !a.error.empty() || !a.positional.empty() || !a.get("out")) {
    std::fprintf(help ? stdout : stderr, "%s%susage: mvalign-sim synth --out DIR [options]\n%s"
                 "  --video                 render video.avi (shaded body, MJPG)\n"
                 "  --video-in-recording    also put the frames (JPEG) into session.mcap\n"
                 "  --no-openpose           skip the OpenPose JSON folder\n"
                 "  --no-recording          skip session.mcap\n"
                 "  --sync-box              a sync box's edges in session.mcap (/sync: camera channel 0, mocap 1; simultaneous)\n",
                 a.error.c_str(), a.error.empty() ? "" : "\n\n", kSessionOptionsHelp);
    return help ? 0 : 2;
  }
  const auto start = std::chrono::steady_clock::now();
  Result<Session> s = synthesize_session(o);
  if (!s) {
    std::fprintf(stderr, "mvalign-sim: %s\n", s.status().message().c_str());
    return 1;
  }
  SessionFileOptions fo;
  fo.openpose = !a.has("no-openpose");
  fo.recording = !a.has("no-recording");
  fo.video = a.has("video") || a.has("video-in-recording");
  fo.video_in_recording = a.has("video-in-recording");
  Result<std::vector<std::filesystem::path>> files = write_session_files(*s, *a.get("out"), fo);
  if (!files) {
    std::fprintf(stderr, "mvalign-sim: %s\n", files.status().message().c_str());
    return 1;
  }
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("%s session: %d mocap frames at %.0f Hz (%.1f s), %zu video frames at %.2f fps, camera %.1f m away; %.1f s\n",
              std::string(pairing_name(o.pairing)).c_str(), s->mocap.mocap.frame_count, s->mocap.mocap.rate_hz, s->mocap.mocap.duration_s(),
              s->frames.size(), o.clock.rate_hz, (s->rig.nominal.centre_in_world() - Eigen::Vector3d(0, 0, 1)).head<2>().norm(), took);
  for (const auto& f : *files) std::printf("  %s\n", f.string().c_str());
  return 0;
}

}  // namespace mvalign::sim
