// mvalign triangulate: 3D joints from the 2D joints of synchronised calibrated cameras (the
// mocap of a studio without a mocap system, or a reference performance to align another camera
// to): each joint by DLT over the views that agree (align/triangulate.hpp), written as TRC or CSV.
#include <cstdio>
#include <filesystem>

#include "align/triangulate.hpp"
#include "app/align_command.hpp"
#include "core/command_line.hpp"
#include "formats/calibration.hpp"
#include "formats/file_bytes.hpp"
#include "formats/load.hpp"
#include "formats/point_csv.hpp"
#include "formats/trc.hpp"

namespace mvalign::app {
namespace {

constexpr const char* kUsage =
    "usage: mvalign triangulate --calibration FILE --view CAMERA=PATH --view CAMERA=PATH [...] --rate HZ --out FILE.trc|FILE.csv\n"
    "  --calibration FILE    every camera's intrinsics and pose (.qca.txt, .toml, Panoptic .json, .yml)\n"
    "  --view CAMERA=PATH    a camera of the calibration (its name, or its number from 1) and its\n"
    "                        2D joints (OpenPose JSON folder, keypoints CSV, MediaPipe JSON); two or more\n"
    "  --rate HZ             the views' frame rate (their frames are synchronised: frame i of each at i / HZ)\n"
    "  --min-confidence C    detections below C are not used (default 0.3)\n"
    "  --max-error PX        a view further than PX from the point of the others is dropped (default 25)\n"
    "  --out FILE            .trc or .csv: joint centres in the calibration's world [m], frame i = video frame i\n";

int fail(const std::string& what) {
  std::fprintf(stderr, "mvalign triangulate: %s\n", what.c_str());
  return 1;
}

const CameraCalibration* camera_named(const CalibrationSet& set, const std::string& name) {
  if (const CameraCalibration* c = set.find(name)) return c;
  double number = 0;
  if (parse_positive(name, &number) && number == static_cast<int>(number) && number <= static_cast<double>(set.cameras.size()))
    return &set.cameras[static_cast<std::size_t>(number) - 1];
  return nullptr;
}

}  // namespace

int run_triangulate(const std::vector<std::string>& argv) {
  Args a = parse_args(argv, {"calibration", "view", "rate", "min-confidence", "max-error", "out"});
  if (a.has("help")) return std::fputs(kUsage, stdout), 0;
  TriangulateOptions options;
  const double rate_hz = a.number("rate", 0.1, 10000).value_or(0);
  options.min_confidence = a.number("min-confidence", 0, 1).value_or(options.min_confidence);
  options.max_reprojection_px = a.number("max-error", 0.1, 10000).value_or(options.max_reprojection_px);
  const std::vector<std::string> views = a.options.count("view") ? a.options.at("view") : std::vector<std::string>{};
  if (!a.error.empty() || !a.positional.empty() || !a.get("calibration") || !a.get("out") || views.size() < 2 || !(rate_hz > 0)) {
    if (!a.error.empty()) std::fprintf(stderr, "mvalign triangulate: %s\n", a.error.c_str());
    std::fputs(kUsage, stderr);
    return 2;
  }
  const std::filesystem::path out = *a.get("out");
  if (out.extension() != ".trc" && out.extension() != ".csv") return fail("--out " + out.string() + ": wants a .trc or .csv file");
  Result<CalibrationSet> set = read_calibration(*a.get("calibration"));
  if (!set) return fail(set.status().message());
  std::vector<KeypointSequence> sequences;
  std::vector<const CameraCalibration*> cameras;
  sequences.reserve(views.size());
  for (const std::string& v : views) {
    const auto eq = v.find('=');
    if (eq == std::string::npos) return fail("--view wants CAMERA=PATH, got '" + v + "'");
    const CameraCalibration* cam = camera_named(*set, v.substr(0, eq));
    if (!cam) {
      std::string names;
      for (const CameraCalibration& c : set->cameras) names += (names.empty() ? "" : ", ") + c.name;
      return fail(*a.get("calibration") + " has no camera '" + v.substr(0, eq) + "' (it has " + names + ")");
    }
    Result<KeypointSequence> kp = load_keypoints(v.substr(eq + 1), {});
    if (!kp) return fail(kp.status().message());
    cameras.push_back(cam);
    sequences.push_back(std::move(*kp));
  }
  std::vector<const KeypointSequence*> view_ptrs;
  for (const KeypointSequence& s : sequences) view_ptrs.push_back(&s);
  Result<MocapSequence> joints = triangulate_views(view_ptrs, cameras, rate_hz, options);
  if (!joints) return fail(joints.status().message());
  int present = 0;
  for (std::uint8_t v : joints->valid) present += v;
  const MarkerSequence markers = joints_as_markers(*joints);
  const std::string bytes = out.extension() == ".trc" ? write_trc(markers, out.filename().string()) : write_point_csv(markers);
  if (Status st = write_file_atomic(out, bytes); !st) return fail(st.message());
  std::printf("wrote %s: %d frames at %g Hz, %.1f%% of the joints placed (seen by two views that agree)\n", out.string().c_str(),
              joints->frame_count, rate_hz, 100.0 * present / std::max<std::size_t>(1, joints->valid.size()));
  return 0;
}

}  // namespace mvalign::app
