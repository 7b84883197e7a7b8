#include "app/inspect.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

#include "app/alignment_output.hpp"
#include "app/sample_session.hpp"
#include "formats/c3d.hpp"
#include "formats/calibration.hpp"
#include "formats/file_bytes.hpp"
#include "formats/load.hpp"
#include "io/recording/session_recording.hpp"
#include "io/wire/envelope_codec.hpp"

namespace mvalign::app {
namespace {

void print_source(const SourceInfo& s) {
  if (s.units == "px") std::printf("  units       px\n");
  else if (!s.units.empty()) std::printf("  units       %s in the file (converted to m, Z up)\n", s.units.c_str());
  if (!s.up_axis.empty()) std::printf("  up axis     %s in the file\n", s.up_axis.c_str());
  if (!s.notes.empty()) std::printf("  notes       %s\n", s.notes.c_str());
  for (const auto& w : s.warnings) std::printf("  warning     %s\n", w.c_str());
}

// Gap statistics of one point track: frames missing, number of gaps, longest gap.
struct Gaps { int missing = 0, gaps = 0, longest = 0; };
template <class Valid>
Gaps gaps_of(int frames, Valid valid) {
  Gaps g;
  int run = 0;
  for (int f = 0; f < frames; ++f) {
    if (valid(f)) { run = 0; continue; }
    ++g.missing;
    if (run++ == 0) ++g.gaps;
    g.longest = std::max(g.longest, run);
  }
  return g;
}

void print_gap_line(const std::string& name, const Gaps& g, int frames) {
  std::printf("    %-14s %5.1f%% missing, %d gaps, longest %d frames\n", name.c_str(),
              frames > 0 ? 100.0 * g.missing / frames : 0.0, g.gaps, g.longest);
}

void print_rate(double rate_hz, int frames) {
  if (rate_hz > 0)
    std::printf("  rate        %.6g Hz, %d frames, %.3f s\n", rate_hz, frames, frames / rate_hz);
  else
    std::printf("  rate        not stated, %d frames\n", frames);
}

void print_markers(const MarkerSequence& m) {
  print_rate(m.rate_hz, m.frame_count);
  std::printf("  markers     %d:", m.marker_count());
  for (const auto& n : m.names) std::printf(" %s", n.c_str());
  std::printf("\n");
  int with_gaps = 0;
  for (int i = 0; i < m.marker_count(); ++i)
    with_gaps += gaps_of(m.frame_count, [&](int f) { return m.valid[m.at(f, i)] != 0; }).missing > 0;
  std::printf("  gaps        %d of %d markers have gaps\n", with_gaps, m.marker_count());
  for (int i = 0; i < m.marker_count(); ++i) {
    const Gaps g = gaps_of(m.frame_count, [&](int f) { return m.valid[m.at(f, i)] != 0; });
    if (g.missing > 0) print_gap_line(m.names[static_cast<std::size_t>(i)], g, m.frame_count);
  }
}

void print_joints(const MocapSequence& s) {
  std::printf("  joints      %d canonical joints in metres, Z up\n", kJointCount);
  for (int j = 0; j < kJointCount; ++j) {
    const Gaps g = gaps_of(s.frame_count, [&](int f) { return s.has(f, joint_at(j)); });
    if (g.missing > 0) print_gap_line(std::string(joint_name(joint_at(j))), g, s.frame_count);
  }
  if (s.frame_count > 0) {
    double top = -1e9, bottom = 1e9;
    for (int f = 0; f < s.frame_count; ++f)
      if (s.has(f, Joint::kHead) && s.has(f, Joint::kRAnkle)) {
        top = std::max(top, s.pos(f, Joint::kHead).z());
        bottom = std::min(bottom, s.pos(f, Joint::kRAnkle).z());
      }
    if (top > bottom) std::printf("  height      head centre %.2f m above the lowest ankle\n", top - bottom);
  }
}

int inspect_mocap_like(const std::filesystem::path& path, FileKind kind, MocapLoadOptions options) {
  options.allow_truncated = true;  // inspect says what is there, truncation included
  auto fail = [](const Status& st) {
    std::fprintf(stderr, "mvalign inspect: %s\n", st.message().c_str());
    return 1;
  };
  if (kind == FileKind::kBvh) {
    Result<MocapSequence> s = load_mocap(path, options);
    if (!s) return fail(s.status());
    print_rate(s->rate_hz, s->frame_count);
    print_source(s->source);
    print_joints(*s);
    return 0;
  }
  // Markers (read once), then the joints derived from them.
  Result<MarkerSequence> m = Status(ErrorCode::kNotFound, "");
  if (kind == FileKind::kC3d) {
    Result<C3dFile> c3d = read_c3d(path, {.allow_truncated = true});
    if (!c3d) return fail(c3d.status());
    std::printf("  storage     %s, %s, POINT:SCALE %g\n", c3d->processor.c_str(), c3d->float_storage ? "float" : "integer", c3d->point_scale);
    if (c3d->analog_channels > 0) std::printf("  analog      %d channels at %g Hz (skipped)\n", c3d->analog_channels, c3d->analog_rate_hz);
    m = std::move(c3d->markers);
  } else {
    m = load_markers(path, options);
    if (!m) return fail(m.status());
  }
  print_markers(*m);
  print_source(m->source);
  Result<MocapSequence> s = markers_to_mocap(*m, options.plugin_gait);
  if (!s) {
    std::printf("  joints      not derivable: %s\n", s.status().message().c_str());
    return 0;
  }
  print_joints(*s);
  return 0;
}

int inspect_keypoints(const std::filesystem::path& path, const KeypointReadOptions& options) {
  Result<KeypointSequence> k = load_keypoints(path, options);
  if (!k) { std::fprintf(stderr, "mvalign inspect: %s\n", k.status().message().c_str()); return 1; }
  print_rate(k->rate_hz, k->frame_count());
  if (k->frame_count() > 0)
    std::printf("  frames      %lld to %lld\n", static_cast<long long>(k->frame_index.front()),
                static_cast<long long>(k->frame_index.back()));
  std::printf("  layout      %s, mapped to %d canonical joints\n", k->layout.c_str(), kJointCount);
  int multi = 0;
  for (std::uint8_t n : k->person_count) multi += n > 1;
  if (multi > 0) std::printf("  people      %d frames have more than one person (the main one is kept)\n", multi);
  for (int j = 0; j < kJointCount; ++j) {
    const Gaps g = gaps_of(k->frame_count(), [&](int r) { return k->has(r, joint_at(j)); });
    if (g.missing > 0) print_gap_line(std::string(joint_name(joint_at(j))), g, k->frame_count());
  }
  print_source(k->source);
  return 0;
}

int inspect_calibration(const std::filesystem::path& path) {
  Result<CalibrationSet> set = read_calibration(path);
  if (!set) { std::fprintf(stderr, "mvalign inspect: %s\n", set.status().message().c_str()); return 1; }
  std::printf("  format      %s, %zu cameras (%s)\n", set->format.c_str(), set->cameras.size(), set->notes.c_str());
  for (const auto& c : set->cameras) {
    const Intrinsics& in = c.intrinsics;
    std::printf("    %-10s %dx%d px, f %.1f/%.1f px, c %.1f,%.1f px", c.name.c_str(), in.width_px, in.height_px, in.fx_px, in.fy_px,
                in.cx_px, in.cy_px);
    if (c.has_pose) {
      const Eigen::Vector3d centre = c.centre_in_world();
      std::printf(", centre (%.3f, %.3f, %.3f) m", centre.x(), centre.y(), centre.z());
    }
    std::printf("\n");
  }
  return 0;
}

int inspect_message(const std::filesystem::path& path) {
  Result<std::string> bytes = read_file_bytes(path, wire::kMaxMessageBytes);
  if (!bytes) { std::fprintf(stderr, "mvalign inspect: %s\n", bytes.status().message().c_str()); return 1; }
  Result<Message> m = wire::decode(*bytes);
  if (!m) { std::fprintf(stderr, "mvalign inspect: %s: %s\n", path.string().c_str(), m.status().message().c_str()); return 1; }
  std::printf("  message     %s\n", wire::describe(*m).c_str());
  return 0;
}

int inspect_recording(const std::filesystem::path& path) {
  Result<recording::Player> player = recording::Player::open(path);
  if (!player) { std::fprintf(stderr, "mvalign inspect: %s\n", player.status().message().c_str()); return 1; }
  struct Topic { std::uint64_t messages = 0, undecodable = 0, first_ns = 0, last_ns = 0; };
  std::map<std::string, Topic> topics;
  // The sync box's streams, per box and channel: edges, their rate on the box's clock, counter
  // gaps, and how many carry a host time.
  struct SyncChannel { std::uint64_t edges = 0, gaps = 0, with_host = 0, first_counter = 0, last_counter = 0; std::int64_t first_ns = 0, last_ns = 0, worst_uncertainty_ns = 0; };
  std::map<std::pair<std::uint32_t, int>, SyncChannel> sync;
  for (;;) {
    Result<std::optional<recording::RecordedMessage>> m = player->next();
    if (!m) { std::fprintf(stderr, "mvalign inspect: %s\n", m.status().message().c_str()); return 1; }
    if (!m->has_value()) break;
    Topic& t = topics[(*m)->topic];
    if (t.messages++ == 0) t.first_ns = (*m)->log_time_ns;
    t.last_ns = (*m)->log_time_ns;
    const std::string& e = (*m)->envelope;
    const auto decoded = wire::decode(std::span<const std::uint8_t>(reinterpret_cast<const std::uint8_t*>(e.data()), e.size()));
    if (!decoded) {
      ++t.undecodable;
    } else if (const auto* edge = std::get_if<SyncEvent>(&decoded->payload)) {
      SyncChannel& c = sync[{edge->box_id, edge->channel}];
      if (c.edges++ == 0) {
        c.first_counter = edge->counter;
        c.first_ns = edge->t_ns;
      } else if (edge->counter > c.last_counter + 1) {
        c.gaps += edge->counter - c.last_counter - 1;
      }
      c.last_counter = edge->counter;
      c.last_ns = edge->t_ns;
      if (edge->host_uncertainty_ns >= 0) {
        ++c.with_host;
        c.worst_uncertainty_ns = std::max(c.worst_uncertainty_ns, edge->host_uncertainty_ns);
      }
    }
  }
  std::printf("  state       %s\n", player->complete() ? "complete (summary and footer)"
                                     : player->truncated() ? "cut off inside a record: every record before it was read"
                                                           : "not closed (no footer): every record was read");
  for (const auto& [name, t] : topics)
    std::printf("  %-11s %llu messages over %.3f s%s\n", name.c_str(), static_cast<unsigned long long>(t.messages),
                (t.last_ns - t.first_ns) * 1e-9,
                t.undecodable ? (", " + std::to_string(t.undecodable) + " not valid Envelopes").c_str() : "");
  for (const auto& [key, c] : sync) {
    const double span_s = (c.last_ns - c.first_ns) * 1e-9;
    const std::string name = key.second >= 0x80 ? "trigger output " + std::to_string(key.second - 0x80) : "input " + std::to_string(key.second);
    std::printf("  sync        box %08x %-16s %llu edges, %.3f Hz on the box's clock, counters %llu to %llu, %llu missing",
                key.first, name.c_str(), static_cast<unsigned long long>(c.edges), span_s > 0 ? (c.edges - 1) / span_s : 0.0,
                static_cast<unsigned long long>(c.first_counter), static_cast<unsigned long long>(c.last_counter), static_cast<unsigned long long>(c.gaps));
    if (c.with_host) std::printf(", host time on %llu (uncertainty up to %.0f us)", static_cast<unsigned long long>(c.with_host), c.worst_uncertainty_ns * 1e-3);
    else std::printf(", no host time");
    std::printf("\n");
  }
  return 0;
}

int inspect_joint_table(const std::filesystem::path& path) {
  Result<JointTable> t = read_joint_table(path);
  if (!t) { std::fprintf(stderr, "mvalign inspect: %s\n", t.status().message().c_str()); return 1; }
  std::printf("  frames      %zu video frames", t->video_frame.size());
  if (!t->video_frame.empty())
    std::printf(" (%lld to %lld), mocap time %.3f to %.3f s", static_cast<long long>(t->video_frame.front()),
                static_cast<long long>(t->video_frame.back()), t->mocap_time_s.front(), t->mocap_time_s.back());
  std::printf("\n  joints      %d canonical joints [px]\n", kJointCount);
  return 0;
}

}  // namespace

int inspect_path(const std::filesystem::path& path, const InspectOptions& options) {
  const FileKind kind = guess_file_kind(path);
  const KeypointFormat* keypoints = kind == FileKind::kKeypoints ? keypoint_format_of(path) : nullptr;
  std::printf("%s\n  kind        %s\n", path.string().c_str(), keypoints ? std::string(keypoints->name).c_str() : file_kind_name(kind));
  switch (kind) {
    case FileKind::kC3d:
    case FileKind::kBvh:
    case FileKind::kTrc:
    case FileKind::kPointCsv: return inspect_mocap_like(path, kind, options.mocap);
    case FileKind::kKeypoints: return inspect_keypoints(path, options.keypoints);
    case FileKind::kCalibration: return inspect_calibration(path);
    case FileKind::kMessage: return inspect_message(path);
    case FileKind::kJointTable: return inspect_joint_table(path);
    case FileKind::kRecording: return inspect_recording(path);
    default:
      std::fprintf(stderr, "mvalign inspect: %s: unknown kind of file (expected C3D, BVH, TRC, CSV, OpenPose JSON or a calibration)\n",
                   path.string().c_str());
      return 1;
  }
}

int run_inspect(const std::vector<std::string>& args) {
  constexpr const char* kUsage =
      "usage: mvalign inspect [options] FILE... | --sample [DIR]\n"
      "  --units U            length unit of BVH/TRC/CSV files: m, cm, mm, in, cmu (default: stated or guessed)\n"
      "  --up AXIS            up axis of TRC/CSV (X, Y, Z) or BVH (Y, Z)\n"
      "  --joint NAME=SOURCE  take canonical joint NAME from the BVH joint SOURCE (repeatable)\n"
      "  --layout NAME        keypoint layout: body25, body25b, coco17, coco18, mediapipe33, h36m17, panoptic19\n"
      "  --rate HZ            video frame rate of keypoint files\n";
  if (args.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  if (std::find(args.begin(), args.end(), "--help") != args.end() || std::find(args.begin(), args.end(), "-h") != args.end())
    return std::fputs(kUsage, stdout), 0;
  InspectOptions options;
  options.mocap.allow_truncated = true;  // inspect says what is there, truncation included
  std::vector<std::filesystem::path> paths;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string* {
      if (i + 1 >= args.size()) { std::fprintf(stderr, "mvalign inspect: %s needs a value\n%s", a.c_str(), kUsage); return nullptr; }
      return &args[++i];
    };
    if (a == "--sample") {
      const std::filesystem::path dir = i + 1 < args.size() && !args[i + 1].starts_with("--")
                                            ? std::filesystem::path(args[++i])
                                            : std::filesystem::temp_directory_path() / "mvalign-sample";
      Result<std::vector<std::filesystem::path>> files = write_sample_session(dir, {.duration_s = 30});
      if (!files) { std::fprintf(stderr, "mvalign inspect: %s\n", files.status().message().c_str()); return 1; }
      std::printf("built-in sample session (30 s) written to %s\n\n", dir.string().c_str());
      for (const auto& f : *files)
        if (guess_file_kind(f) != FileKind::kUnknown) paths.push_back(f);
    } else if (a == "--units" || a == "--up" || a == "--joint" || a == "--layout" || a == "--rate") {
      const std::string* v = value();
      if (!v) return 2;
      if (a == "--units") options.mocap.bvh.units = options.mocap.points.units = *v;
      if (a == "--up") options.mocap.bvh.up_axis = options.mocap.points.up_axis = *v;
      if (a == "--layout") options.keypoints.layout = *v;
      if (a == "--rate" && !(std::sscanf(v->c_str(), "%lf", &options.keypoints.rate_hz) == 1 && options.keypoints.rate_hz > 0)) {
        std::fprintf(stderr, "mvalign inspect: --rate %s is not a positive number\n", v->c_str());
        return 2;
      }
      if (a == "--joint") {
        const auto eq = v->find('=');
        if (eq == std::string::npos) { std::fprintf(stderr, "mvalign inspect: --joint wants NAME=SOURCE, got '%s'\n", v->c_str()); return 2; }
        options.mocap.bvh.joint_names[v->substr(0, eq)] = v->substr(eq + 1);
      }
    } else if (a.starts_with("--")) {
      std::fprintf(stderr, "mvalign inspect: unknown option %s\n%s", a.c_str(), kUsage);
      return 2;
    } else {
      paths.emplace_back(a);
    }
  }
  int rc = 0;
  for (const auto& p : paths) {
    rc = std::max(rc, inspect_path(p, options));
    std::printf("\n");
  }
  return rc;
}

}  // namespace mvalign::app
