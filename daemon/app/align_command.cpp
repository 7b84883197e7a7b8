#include "app/align_command.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "app/alignment_output.hpp"
#include "app/overlay_video.hpp"
#include "app/plots.hpp"
#include "align/options_table.hpp"
#include "app/sample_session.hpp"
#include "core/command_line.hpp"
#include "formats/calibration.hpp"
#include "formats/file_bytes.hpp"
#include "formats/keypoints_csv.hpp"
#include "formats/load.hpp"
#include "formats/settings_file.hpp"
#include "formats/time_map.hpp"
#include "formats/text/json.hpp"

namespace mvalign::app {
namespace {

namespace fs = std::filesystem;

int fail(const std::string& what) {
  std::fprintf(stderr, "mvalign: %s\n", what.c_str());
  return 1;
}

constexpr int kNotCredible = 3;  // exit status: written, but not to be believed

constexpr const char* kAlignUsage =
    "usage: mvalign align --mocap FILE --keypoints DIR|FILE --out DIR [options]\n"
    "  --mocap FILE          reference performance: C3D, BVH, TRC or CSV\n"
    "  --keypoints PATH      video joints: OpenPose JSON folder/file, keypoints CSV, MediaPipe landmarks JSON\n"
    "  --camera FILE         intrinsics (and a starting pose): .yml, .toml, .qca.txt, Panoptic .json;\n"
    "                        without it the focal length is estimated too\n"
    "  --camera-name NAME    which camera of a multi-camera calibration (default: the first)\n"
    "  --intrinsics-only     take only the intrinsics from --camera: its pose does not start the search\n"
    "  --rate HZ             video frame rate (default: from the keypoints file)\n"
    "  --image-size WxH      image size when there is no camera file\n"
    "  --layout NAME         keypoint layout (default: from the data)\n"
    "  --units U, --up AXIS, --joint NAME=SOURCE   as for mvalign inspect\n"
    "  --pairing P           together (one performance recorded by both: the warp is a line, offset + drift),\n"
    "                        apart (another take or performer) or auto (the default: decided from the data)\n"
    "  known timing (only the camera and the per-frame offsets are fitted; clips of a second are enough):\n"
    "  --sync                video frame i is at mocap time T0 + i / rate (T0: the mocap's first frame,\n"
    "                        plus --sync-offset S); a sync box or both recordings started by one trigger\n"
    "  --time-map FILE       CSV with video_frame and mocap_time_s columns (an alignment.csv is one)\n"
    "  --video FILE          the video itself: writes DIR/overlay.mp4 (H.264: projected skeleton and detections)\n"
    "  --out DIR             writes alignment.csv, alignment.json, report.md (with PNG plots), detected.csv\n"
    "  --config FILE         the method's options as TOML ([offline], [offline.clean], ...)\n"
    "  --set KEY=VALUE       one option, e.g. --set offline.band_s=2 (repeatable; after --config)\n"
    "  --print-config        print every option with its meaning, unit and value as TOML, and exit\n"
    "exit status: 0 aligned; 1 an error (named); 2 a usage error; 3 aligned and written, but not credible\n"
    "(the joints, the time or the camera do not hold up: report.md says which)\n";

}  // namespace

int run_align(const std::vector<std::string>& argv) {
  Args a = parse_args(argv, {"mocap", "keypoints", "camera", "camera-name", "rate", "image-size", "layout", "units", "up", "joint", "out", "video",
                                   "config", "set", "pairing", "sync-offset", "time-map"},
                             {"print-config", "sync", "intrinsics-only"});
  if (a.has("help")) {
    std::fputs(kAlignUsage, stdout);
    return 0;
  }
  OfflineAlignOptions options;
  SettingsTable settings;
  bind_offline_options(&settings, "offline", &options);
  if (a.error.empty()) {
    const auto set = a.options.find("set");
    const Status st = apply_settings(settings, a.get("config") ? *a.get("config") : "", set == a.options.end() ? std::vector<std::string>{} : set->second);
    if (!st) return fail(st.message());
    if (const auto* p = a.get("pairing")) options.pairing = *p;
    if (const Status valid = options.check(); !valid) return fail(valid.message());
    if (a.has("print-config")) {
      std::fputs(settings.describe("mvalign align options").c_str(), stdout);
      return 0;
    }
  }
  if (!a.error.empty() || !a.positional.empty() || !a.get("mocap") || !a.get("keypoints") || !a.get("out")) {
    if (!a.error.empty()) std::fprintf(stderr, "mvalign align: %s\n", a.error.c_str());
    std::fputs(kAlignUsage, stderr);
    return 2;
  }
  MocapLoadOptions mo;
  if (const auto* u = a.get("units")) mo.bvh.units = mo.points.units = *u;
  if (const auto* u = a.get("up")) mo.bvh.up_axis = mo.points.up_axis = *u;
  if (a.options.count("joint"))
    for (const std::string& j : a.options.at("joint")) {
      const auto eq = j.find('=');
      if (eq == std::string::npos) return fail("--joint wants NAME=SOURCE, got '" + j + "'");
      mo.bvh.joint_names[j.substr(0, eq)] = j.substr(eq + 1);
    }
  std::fprintf(stderr, "reading %s\n", a.get("mocap")->c_str());
  Result<MocapSequence> mocap = load_mocap(*a.get("mocap"), mo);
  if (!mocap) return fail(mocap.status().message());
  KeypointReadOptions ko;
  if (const auto* l = a.get("layout")) ko.layout = *l;
  if (const auto* size = a.get("image-size")) {
    if (std::sscanf(size->c_str(), "%dx%d", &ko.image_width_px, &ko.image_height_px) != 2 || ko.image_width_px <= 0 || ko.image_height_px <= 0)
      return fail("--image-size wants WxH, got '" + *size + "'");
  }
  double rate_given = 0;
  if (const auto* r = a.get("rate")) {
    if (!parse_positive(*r, &rate_given)) return fail("--rate " + *r + " is not a positive number");
  }
  std::fprintf(stderr, "reading %s\n", a.get("keypoints")->c_str());
  Result<KeypointSequence> kp = load_keypoints(*a.get("keypoints"), ko);
  if (!kp) return fail(kp.status().message());
  // Frame rates that disagree would stretch every time: refuse rather than guess which is right.
  const auto disagree = [](double x, double y) { return x > 0 && y > 0 && std::abs(x - y) > 0.001 * std::max(x, y); };
  if (disagree(rate_given, kp->rate_hz))
    return fail("--rate " + *a.get("rate") + " disagrees with " + *a.get("keypoints") + ", which states " + std::to_string(kp->rate_hz) + " Hz");
  if (rate_given > 0) kp->rate_hz = rate_given;
  if (const auto* v = a.get("video")) {
    Result<double> fps = video_frame_rate(*v);
    if (!fps) return fail(fps.status().message());
    if (*fps > 0 && kp->rate_hz > 0 && std::abs(*fps - kp->rate_hz) > 0.01 * *fps)
      return fail("frame rates disagree: " + *v + " runs at " + std::to_string(*fps) + " Hz, the keypoints at " + std::to_string(kp->rate_hz) + " Hz");
    if (!(kp->rate_hz > 0)) kp->rate_hz = *fps;
  }

  std::vector<double> known_times;
  if (a.has("sync") && a.get("time-map")) return fail("--sync and --time-map both give the timing: choose one");
  if (a.get("sync-offset") && !a.has("sync")) return fail("--sync-offset goes with --sync");
  if (a.has("sync")) {
    const double offset_s = a.number("sync-offset", -1e7, 1e7).value_or(0);
    if (!a.error.empty()) return fail(a.error);
    if (!(kp->rate_hz > 0)) return fail("--sync needs the video frame rate: give --rate");
    known_times = times_from_sync(*kp, kp->rate_hz, mocap->start_time_s + offset_s);
  } else if (const auto* m = a.get("time-map")) {
    Result<TimeMap> map = read_time_map(*m);
    if (!map) return fail(map.status().message());
    Result<std::vector<double>> t = times_from_map(*map, *kp, *m);
    if (!t) return fail(t.status().message());
    known_times = std::move(*t);
  }

  AlignInput in;
  in.mocap = &*mocap;
  if (!known_times.empty()) in.known_mocap_time_s = &known_times;
  in.keypoints = &*kp;
  in.video_rate_hz = kp->rate_hz;
  if (!(in.video_rate_hz > 0)) return fail(*a.get("keypoints") + " does not state the video frame rate: give --rate");
  in.intrinsics.width_px = kp->image_width_px;
  in.intrinsics.height_px = kp->image_height_px;
  if (const auto* c = a.get("camera")) {
    Result<CalibrationSet> set = read_calibration(*c);
    if (!set) return fail(set.status().message());
    const CameraCalibration* cam = &set->cameras.front();
    if (const auto* name = a.get("camera-name")) {
      cam = set->find(*name);
      if (!cam) return fail(*c + ": no camera named '" + *name + "'");
    }
    in.intrinsics = cam->intrinsics;
    // A pose from another world frame would mislead; the mocap world is only shared when the
    // calibration came with the mocap, so the pose is a starting point, not a constraint.
    if (cam->has_pose && !a.has("intrinsics-only")) in.initial_cam_from_world = cam->cam_from_world;
  }
  if (a.get("image-size")) {
    in.intrinsics.width_px = ko.image_width_px;
    in.intrinsics.height_px = ko.image_height_px;
  }
  if (in.intrinsics.width_px <= 0) return fail("the image size is unknown: give --camera or --image-size WxH");

  options.progress = [](const std::string& stage, double done) { std::fprintf(stderr, "[%3.0f%%] %s\n", 100 * done, stage.c_str()); };
  Result<AlignmentRecord> rec = align_offline(in, options);
  if (!rec) return fail(rec.status().message());

  const fs::path out = *a.get("out");
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) return fail(out.string() + ": cannot create: " + ec.message());
  std::string inputs = "{\"mocap\": ";
  json::append_quoted(&inputs, *a.get("mocap"));
  inputs += ", \"keypoints\": ";
  json::append_quoted(&inputs, *a.get("keypoints"));
  inputs += ", \"camera\": ";
  json::append_quoted(&inputs, a.get("camera") ? *a.get("camera") : "");
  inputs += ", \"video_rate_hz\": " + std::to_string(in.video_rate_hz) + ", \"layout\": ";
  json::append_quoted(&inputs, kp->layout);
  inputs += "}";
  // Plots first, so that the report can show them.
  Result<std::vector<std::string>> plots = write_alignment_plots(out, *rec, in.video_rate_hz);
  if (!plots) return fail(plots.status().message());
  std::string report = alignment_report(*rec, "mvalign alignment of " + fs::path(*a.get("keypoints")).filename().string() + " to " +
                                                  fs::path(*a.get("mocap")).filename().string());
  report += "\n## Figures\n\n";
  for (const std::string& p : *plots) report += "![" + p + "](" + p + ")\n\n";
  for (const auto& [name, bytes] : std::vector<std::pair<std::string, std::string>>{{"alignment.csv", alignment_csv(*rec)},
                                                                                    {"alignment.json", alignment_json(*rec, inputs)},
                                                                                    {"report.md", report},
                                                                                    {"detected.csv", write_keypoints_csv(*kp)}}) {
    if (Status st = write_file_atomic(out / name, bytes); !st) return fail(st.message());
  }
  if (const auto* v = a.get("video")) {
    std::fprintf(stderr, "drawing the overlay on %s\n", v->c_str());
    Result<int> frames = write_overlay_video(*v, *rec, *kp, out / "overlay.mp4");
    if (!frames) return fail(frames.status().message());
    std::printf("wrote %s (%d frames)\n", (out / "overlay.mp4").string().c_str(), *frames);
  }
  const PairingResult& pairing = rec->pairing;
  if (in.known_mocap_time_s) {
    std::printf("aligned %zu video frames with the known timing (%s): mocap time = %.6f x video time %+.4f s\n", rec->frames.size(),
                a.has("sync") ? "--sync" : "--time-map", rec->global.scale, rec->global.offset_s);
  } else if (pairing.together) {
    std::printf("aligned %zu video frames, recorded together (%s): mocap time = %.6f x video time %+.4f s (drift %.0f ppm)\n", rec->frames.size(),
                pairing.asked == "together" ? "as asked" : "decided from the data", pairing.line.scale, pairing.line.offset_s, pairing.line.drift_ppm);
    if (pairing.rows_before_mocap + pairing.rows_after_mocap > 0)
      std::printf("  %d video frames before the mocap starts, %d after it ends (no mocap to show there)\n", pairing.rows_before_mocap,
                  pairing.rows_after_mocap);
  } else {
    std::printf("aligned %zu video frames, recorded apart (%s): time warp by CTW from mocap time = %.6f x video time %+.3f s (confidence %.2f), %zu rounds%s\n",
                rec->frames.size(), pairing.asked == "apart" ? "as asked" : "decided from the data",
                rec->global.scale, rec->global.offset_s, rec->global.confidence, rec->history.size(), rec->converged ? "" : " (not converged)");
  }
  if (!pairing.reason.empty()) std::printf("  pairing: %s\n", pairing.reason.c_str());
  if (std::count_if(rec->hypotheses.begin(), rec->hypotheses.end(), [](const StartHypothesis& h) { return std::isfinite(h.final_px); }) > 1)
    for (std::size_t i = 0; i < rec->hypotheses.size(); ++i)
      std::printf("  %s %s\n", i == 0 ? "start:" : "tried:", describe_hypothesis(rec->hypotheses[i]).c_str());
  for (const auto& w : rec->warnings) std::printf("warning: %s\n", w.c_str());
  for (const CredibilityPart& p : rec->credibility.parts)
    std::printf("  %s %-7s %s\n", p.ok ? "ok " : "NOT", p.name.c_str(), p.detail.c_str());
  std::printf("wrote %s/{alignment.csv, alignment.json, report.md, detected.csv, warp.png, residual_over_time.png, within_d.png, per_joint.png}\n",
              out.string().c_str());
  if (!rec->credibility.credible) {
    std::string failed;
    for (const CredibilityPart& p : rec->credibility.parts)
      if (!p.ok) failed += (failed.empty() ? "" : ", ") + p.name;
    std::fprintf(stderr, "mvalign: NOT CREDIBLE: the %s do not hold up (see above and report.md): is the video of the mocap's routine?\n", failed.c_str());
    return kNotCredible;
  }
  return 0;
}

int run_eval(const std::vector<std::string>& argv) {
  constexpr const char* kUsage = "usage: mvalign eval --truth TRUTH.csv DIR   (DIR written by mvalign align)\n";
  const Args a = parse_args(argv, {"truth"});
  if (a.has("help")) return std::fputs(kUsage, stdout), 0;
  if (!a.error.empty() || a.positional.size() != 1 || !a.get("truth")) {
    if (!a.error.empty()) std::fprintf(stderr, "mvalign eval: %s\n", a.error.c_str());
    std::fputs(kUsage, stderr);
    return 2;
  }
  const fs::path dir = a.positional[0];
  Result<JointTable> truth = read_joint_table(*a.get("truth"));
  if (!truth) return fail(truth.status().message());
  Result<JointTable> ours = read_joint_table(dir / "alignment.csv");
  if (!ours) return fail(ours.status().message());
  // The raw detections, for the side-by-side column.
  std::optional<ErrorTable> raw;
  JointTable detected;
  if (Result<KeypointSequence> det = read_keypoints_csv(dir / "detected.csv")) {
    detected = joint_table(*det, {});
    raw = error_table(*truth, detected);
  }
  const ErrorTable table = error_table(*truth, *ours);
  std::printf("Spatial error against ground truth [px]\n\n%s\n", format_error_tables(table, raw ? &*raw : nullptr).c_str());
  if (Result<std::vector<std::string>> plots = write_truth_plots(dir, *truth, *ours, detected)) {
    std::string names;
    for (const std::string& p : *plots) names += (names.empty() ? "" : ", ") + p;
    std::printf("plots against the truth: %s/{%s}\n\n", dir.string().c_str(), names.c_str());
  } else {
    std::fprintf(stderr, "mvalign eval: %s\n", plots.status().message().c_str());
  }
  // Temporal error of the warp [ms].
  std::map<std::int64_t, double> truth_time;
  for (std::size_t i = 0; i < truth->video_frame.size(); ++i) truth_time[truth->video_frame[i]] = truth->mocap_time_s[i];
  std::vector<double> dt;
  for (std::size_t i = 0; i < ours->video_frame.size(); ++i) {
    auto it = truth_time.find(ours->video_frame[i]);
    if (it != truth_time.end() && std::isfinite(it->second)) dt.push_back((ours->mocap_time_s[i] - it->second) * 1e3);
  }
  if (dt.empty()) return fail("no video frame of " + (dir / "alignment.csv").string() + " is in " + *a.get("truth"));
  double mean = 0, sd = 0, mx = 0;
  for (double d : dt) { mean += d; mx = std::max(mx, std::abs(d)); }
  mean /= static_cast<double>(dt.size());
  for (double d : dt) sd += (d - mean) * (d - mean);
  sd = std::sqrt(sd / static_cast<double>(dt.size()));
  std::vector<double> absdt;
  for (double d : dt) absdt.push_back(std::abs(d));
  std::nth_element(absdt.begin(), absdt.begin() + static_cast<long>(absdt.size() / 2), absdt.end());
  const double median = absdt[absdt.size() / 2];
  std::printf("Temporal error over %zu frames [ms]: mean %.1f, sd %.1f, median |error| %.1f, max |error| %.1f\n", dt.size(), mean, sd,
              median, mx);
  // The same figures for programs (mvalign-client batch): DIR/eval.json.
  char text[640];
  std::snprintf(text, sizeof text,
                "{\n  \"format\": \"mvalign-eval\",\n  \"spatial_px\": {\"mean\": %.4f, \"sd\": %.4f, \"median\": %.4f, \"located_percent\": %.2f},\n"
                "  \"detections_px\": {\"mean\": %.4f, \"median\": %.4f, \"located_percent\": %.2f},\n"
                "  \"temporal_ms\": {\"frames\": %zu, \"mean\": %.4f, \"sd\": %.4f, \"median_abs\": %.4f, \"max_abs\": %.4f}\n}\n",
                table.all.mean, table.all.sd, table.all.median, table.all.located_percent, raw ? raw->all.mean : -1.0,
                raw ? raw->all.median : -1.0, raw ? raw->all.located_percent : -1.0, dt.size(), mean, sd, median, mx);
  if (Status st = write_file_atomic(dir / "eval.json", text); !st) return fail(st.message());
  return 0;
}

int run_sample(const std::vector<std::string>& argv) {
  constexpr const char* kUsage =
      "usage: mvalign sample DIR [--duration S] [--video]\n"
      "  writes the built-in session (5-minute simultaneous Taiji take with ground truth);\n"
      "  --duration sets the routine's length, --video renders video.avi; mvalign-sim synth has every option\n";
  Args a = parse_args(argv, {"duration"}, {"video"});
  if (a.has("help")) return std::fputs(kUsage, stdout), 0;
  SampleOptions options;
  if (auto d = a.number("duration", 10, 3600)) options.duration_s = *d;
  options.video = a.has("video");
  if (!a.error.empty() || a.positional.size() != 1) {
    std::fprintf(stderr, "%s%s%s", a.error.c_str(), a.error.empty() ? "" : "\n", kUsage);
    return 2;
  }
  Result<std::vector<fs::path>> files = write_sample_session(a.positional[0], options);
  if (!files) return fail(files.status().message());
  for (const auto& f : *files) std::printf("wrote %s\n", f.string().c_str());
  return 0;
}

}  // namespace mvalign::app

namespace mvalign::app {

// The overlay video of any alignment in the alignment.csv layout (mvalign align, or a live
// session's results exported by mvalign-client export) on the video it aligns.
int run_overlay(const std::vector<std::string>& argv) {
  constexpr const char* kUsage =
      "usage: mvalign overlay --alignment DIR|alignment.csv --video FILE [--keypoints FILE] --out overlay.mp4\n"
      "  --out FILE ends in .mp4 (H.264) or .avi (Motion JPEG)\n"
      "  draws the projected mocap skeleton (and the detected joints of --keypoints, or DIR/detected.csv) on every frame\n";
  const Args a = parse_args(argv, {"alignment", "video", "keypoints", "out"});
  if (a.has("help")) return std::fputs(kUsage, stdout), 0;
  if (!a.error.empty() || !a.get("alignment") || !a.get("video") || !a.get("out")) {
    if (!a.error.empty()) std::fprintf(stderr, "mvalign overlay: %s\n", a.error.c_str());
    std::fputs(kUsage, stderr);
    return 2;
  }
  fs::path table_path = *a.get("alignment");
  if (fs::is_directory(table_path)) table_path /= "alignment.csv";
  Result<JointTable> table = read_joint_table(table_path);
  if (!table) return fail(table.status().message());
  AlignmentRecord rec;
  for (std::size_t i = 0; i < table->video_frame.size(); ++i) {
    FrameAlignment f;
    f.video_frame = table->video_frame[i];
    f.mocap_time_s = table->mocap_time_s[i];
    f.projected_px = table->joints[i];
    rec.frames.push_back(f);
  }
  KeypointSequence detections;
  const fs::path detected = a.get("keypoints") ? fs::path(*a.get("keypoints")) : table_path.parent_path() / "detected.csv";
  if (a.get("keypoints") || fs::exists(detected)) {
    Result<KeypointSequence> kp = load_keypoints(detected.string(), {});
    if (!kp) return fail(kp.status().message());
    detections = std::move(*kp);
  }
  Result<int> frames = write_overlay_video(*a.get("video"), rec, detections, *a.get("out"));
  if (!frames) return fail(frames.status().message());
  std::printf("wrote %s (%d frames, %zu aligned)\n", a.get("out")->c_str(), *frames, rec.frames.size());
  return 0;
}

}  // namespace mvalign::app
