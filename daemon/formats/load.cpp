#include "formats/load.hpp"

#include "formats/c3d.hpp"
#include "formats/file_bytes.hpp"
#include "formats/keypoint_formats.hpp"
#include "formats/point_csv.hpp"
#include "formats/text/delimited.hpp"

namespace mvalign {

FileKind guess_file_kind(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return keypoint_format_of(KeypointProbe{true, {}, {}}) ? FileKind::kKeypoints : FileKind::kUnknown;
  const std::string ext = file_kind_extension(path);
  if (ext == "c3d") return FileKind::kC3d;
  if (ext == "bvh") return FileKind::kBvh;
  if (ext == "trc") return FileKind::kTrc;
  if (ext == "mva") return FileKind::kMessage;
  if (ext == "mcap") return FileKind::kRecording;
  if (ext == "qca.txt" || ext == "toml" || ext == "yml" || ext == "yaml" || ext == "xml") return FileKind::kCalibration;
  Result<std::string> head = read_file_head(path);
  if (!head) return FileKind::kUnknown;
  // Panoptic calibrations have "cameras"; keypoint files (OpenPose frames: "people") do not.
  if (ext == "json" && head->find("\"cameras\"") != std::string::npos && head->find("\"people\"") == std::string::npos)
    return FileKind::kCalibration;
  if (keypoint_format_of(KeypointProbe{false, ext, *head})) return FileKind::kKeypoints;
  if (ext == "csv" || ext == "tsv") {
    // The header row decides.
    const std::string_view header = text::header_row(*head);
    if (header.starts_with("video_frame,mocap_time_s")) return FileKind::kJointTable;
    // Point CSVs start with a time or frame column; other tables (truth_frames.csv) are not ours to read.
    const std::string_view first = header.substr(0, header.find_first_of(",;\t\r"));
    for (const char* t : {"time_s", "time", "Time", "frame", "Frame", ""})
      if (first == t) return FileKind::kPointCsv;  // (an empty header: the reader says what is wrong)
    return FileKind::kUnknown;
  }
  return FileKind::kUnknown;
}

const char* file_kind_name(FileKind kind) {
  switch (kind) {
    case FileKind::kC3d: return "C3D";
    case FileKind::kBvh: return "BVH";
    case FileKind::kTrc: return "TRC";
    case FileKind::kPointCsv: return "point CSV";
    case FileKind::kKeypoints: return "2D keypoints";
    case FileKind::kCalibration: return "calibration";
    case FileKind::kMessage: return "wire message (Envelope)";
    case FileKind::kRecording: return "session recording (MCAP)";
    case FileKind::kJointTable: return "2D joint table (alignment.csv or ground truth)";
    default: return "unknown";
  }
}

namespace {
Status require_exists(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Status(ErrorCode::kNotFound, path.string() + ": no such file or folder");
  return Status::ok();
}
}  // namespace

Result<MarkerSequence> load_markers(const std::filesystem::path& path, const MocapLoadOptions& options) {
  MVALIGN_RETURN_IF_ERROR(require_exists(path));
  switch (guess_file_kind(path)) {
    case FileKind::kC3d: {
      Result<C3dFile> c3d = read_c3d(path, {.allow_truncated = options.allow_truncated});
      if (!c3d) return c3d.status();
      return std::move(c3d->markers);
    }
    case FileKind::kTrc: return read_trc(path, options.points);
    case FileKind::kPointCsv: return read_point_csv(path, options.points);
    default:
      return Status(ErrorCode::kUnsupported, path.string() + ": not a marker file (expected .c3d, .trc or .csv)");
  }
}

Result<MocapSequence> load_mocap(const std::filesystem::path& path, const MocapLoadOptions& options) {
  MVALIGN_RETURN_IF_ERROR(require_exists(path));
  if (guess_file_kind(path) == FileKind::kBvh) return read_bvh(path, options.bvh);
  Result<MarkerSequence> markers = load_markers(path, options);
  if (!markers) {
    if (markers.status().code() == ErrorCode::kUnsupported)
      return Status(ErrorCode::kUnsupported, path.string() + ": not a mocap file (expected .c3d, .bvh, .trc or .csv)");
    return markers.status();
  }
  return markers_to_mocap(*markers, options.plugin_gait);
}

Result<KeypointSequence> load_keypoints(const std::filesystem::path& path, const KeypointReadOptions& options) {
  MVALIGN_RETURN_IF_ERROR(require_exists(path));
  if (const KeypointFormat* format = keypoint_format_of(path)) return format->read(path, options);
  return Status(ErrorCode::kUnsupported, path.string() + ": not a keypoints file (expected " + keypoint_formats_expected() + ")");
}

}  // namespace mvalign
