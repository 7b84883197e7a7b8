#include "formats/plugin_gait.hpp"

#include <map>
#include <optional>

#include "formats/joint_names.hpp"

namespace mvalign {
namespace {

using Eigen::Vector3d;

// PiG chord: the point J at distance `delta` from C with angle BJC = 90 degrees, in the plane
// of A, B, C, on the side of line BC away from the wand A.
std::optional<Vector3d> chord(const Vector3d& wand, const Vector3d& proximal, const Vector3d& marker, double delta) {
  const Vector3d bc = proximal - marker;
  const double d = bc.norm();
  if (d <= delta || d < 1e-6) return std::nullopt;
  const Vector3d u = bc / d;
  Vector3d w = (wand - marker) - (wand - marker).dot(u) * u;
  if (w.norm() < 1e-9) return std::nullopt;
  const Vector3d v = -w.normalized();
  const double c = delta / d;
  return marker + delta * (c * u + std::sqrt(1 - c * c) * v);
}

// Marker lookup by normalised name ("Subject:LASI" and "lasi" both match "LASI").
class MarkerIndex {
 public:
  explicit MarkerIndex(const MarkerSequence& m) {
    for (const auto& n : m.names) names_.push_back(normalise_joint_name(n));
  }
  std::optional<int> operator()(std::string_view name) const {
    const std::string n = normalise_joint_name(name);
    for (std::size_t i = 0; i < names_.size(); ++i)
      if (names_[i] == n) return static_cast<int>(i);
    return std::nullopt;
  }

 private:
  std::vector<std::string> names_;
};

constexpr std::string_view kRequired[] = {"LASI", "RASI", "LTHI", "RTHI", "LKNE", "RKNE", "LTIB", "RTIB",
                                          "LANK", "RANK", "LSHO", "RSHO", "LELB", "RELB",
                                          "LWRA", "LWRB", "RWRA", "RWRB", "LFHD", "RFHD", "LBHD", "RBHD",
                                          "C7",   "CLAV"};

}  // namespace

Status PluginGaitOptions::check() const {
  for (double v : {marker_radius_m, knee_width_m, ankle_width_m, elbow_width_m, shoulder_offset_m})
    if (!(v >= 0 && v < 0.5)) return invalid_argument("Plug-in-Gait widths and offsets must lie in [0, 0.5) m");
  return Status::ok();
}

bool has_plugin_gait_markers(const MarkerSequence& markers) {
  const MarkerIndex idx(markers);
  for (std::string_view n : kRequired)
    if (!idx(n)) return false;
  return idx("LPSI") && idx("RPSI") ? true : idx("SACR").has_value();
}

Result<MocapSequence> plugin_gait_joints(const MarkerSequence& m, const PluginGaitOptions& o) {
  MVALIGN_RETURN_IF_ERROR(o.check());
  const MarkerIndex idx(m);
  std::string missing;
  for (std::string_view n : kRequired)
    if (!idx(n)) missing += (missing.empty() ? "" : ", ") + std::string(n);
  const bool psis = idx("LPSI") && idx("RPSI");
  if (!psis && !idx("SACR")) missing += (missing.empty() ? "" : ", ") + std::string("LPSI+RPSI or SACR");
  if (!missing.empty())
    return Status(ErrorCode::kNotFound, m.source.path + ": Plug-in-Gait markers missing: " + missing);
  std::map<std::string, int, std::less<>> ids;
  for (std::string_view n : kRequired) ids[std::string(n)] = *idx(n);
  for (std::string_view n : {"LPSI", "RPSI", "SACR", "T10", "STRN"})
    if (idx(n)) ids[std::string(n)] = *idx(n);
  auto id = [&](std::string_view n) { return ids.find(n)->second; };
  const std::optional<int> t10 = idx("T10"), strn = idx("STRN");

  MocapSequence out;
  out.source = m.source;
  out.source.notes += std::string(out.source.notes.empty() ? "" : "; ") +
                      "joints from the Plug-in-Gait marker model (Harrington 2007 hips)";
  out.rate_hz = m.rate_hz;
  out.start_time_s = static_cast<double>(m.first_frame - 1) / m.rate_hz;
  out.resize(m.frame_count);
  const double r = o.marker_radius_m;
  for (int f = 0; f < m.frame_count; ++f) {
    auto get = [&](std::string_view n) -> std::optional<Vector3d> {
      const std::size_t k = m.at(f, id(n));
      return m.valid[k] ? std::optional<Vector3d>(m.position_m[k]) : std::nullopt;
    };
    auto set = [&](Joint j, const std::optional<Vector3d>& p) {
      if (!p) return;
      out.joint_in_world_m[MocapSequence::at(f, j)] = *p;
      out.valid[MocapSequence::at(f, j)] = 1;
    };
    auto mid = [](const std::optional<Vector3d>& a, const std::optional<Vector3d>& b) -> std::optional<Vector3d> {
      if (!a || !b) return std::nullopt;
      return 0.5 * (*a + *b);
    };

    // Pelvis frame and hip centres.
    const auto lasi = get("LASI"), rasi = get("RASI");
    const auto sacrum = psis ? mid(get("LPSI"), get("RPSI")) : get("SACR");
    std::optional<Vector3d> lhjc, rhjc;
    if (lasi && rasi && sacrum) {
      const Vector3d origin = 0.5 * (*lasi + *rasi);
      const Vector3d y = (*lasi - *rasi).normalized();
      const Vector3d back = origin - *sacrum;
      const Vector3d x = (back - back.dot(y) * y).normalized();
      Vector3d z = x.cross(y);
      // A mirrored (left-handed) recording would put the hips above the pelvis: keep z headward.
      if (const auto neck_now = mid(get("C7"), get("CLAV")); neck_now && z.dot(*neck_now - origin) < 0) z = -z;
      const double pw_mm = (*lasi - *rasi).norm() * 1000.0;
      const double pd_mm = back.dot(x) * 1000.0;
      const double ant = (-0.24 * pd_mm - 9.9) / 1000.0, lat = (0.33 * pw_mm + 7.3) / 1000.0,
                   sup = (-0.30 * pw_mm - 10.9) / 1000.0;
      lhjc = origin + ant * x + lat * y + sup * z;
      rhjc = origin + ant * x - lat * y + sup * z;
    }
    set(Joint::kLHip, lhjc);
    set(Joint::kRHip, rhjc);

    auto leg = [&](const std::optional<Vector3d>& hjc, char side, Joint knee, Joint ankle) {
      const std::string s(1, side);
      std::optional<Vector3d> kjc, ajc;
      const auto thi = get(s + "THI"), kne = get(s + "KNE"), tib = get(s + "TIB"), ank = get(s + "ANK");
      if (hjc && thi && kne) kjc = chord(*thi, *hjc, *kne, o.knee_width_m / 2 + r);
      if (kjc && tib && ank) ajc = chord(*tib, *kjc, *ank, o.ankle_width_m / 2 + r);
      set(knee, kjc);
      set(ankle, ajc);
    };
    leg(lhjc, 'L', Joint::kLKnee, Joint::kLAnkle);
    leg(rhjc, 'R', Joint::kRKnee, Joint::kRAnkle);

    // Thorax vertical axis: from the T10/STRN midpoint up to the C7/CLAV midpoint.
    const auto neck = mid(get("C7"), get("CLAV"));
    Vector3d thorax_up = Vector3d::UnitZ();
    if (t10 && strn) {
      const auto low = mid(get("T10"), get("STRN"));
      if (neck && low && (*neck - *low).norm() > 1e-3) thorax_up = (*neck - *low).normalized();
    }
    set(Joint::kNeck, neck);
    const auto fhd = mid(get("LFHD"), get("RFHD")), bhd = mid(get("LBHD"), get("RBHD"));
    set(Joint::kHead, mid(fhd, bhd));

    auto arm = [&](char side, Joint shoulder, Joint elbow, Joint wrist) {
      const std::string s(1, side);
      std::optional<Vector3d> sjc, ejc;
      const auto sho = get(s + "SHO"), elb = get(s + "ELB");
      const auto wjc = mid(get(s + "WRA"), get(s + "WRB"));
      if (sho) sjc = *sho - (o.shoulder_offset_m + r) * thorax_up;
      if (sjc && wjc && elb) ejc = chord(*wjc, *sjc, *elb, o.elbow_width_m / 2 + r);
      set(shoulder, sjc);
      set(elbow, ejc);
      set(wrist, wjc);
    };
    arm('L', Joint::kLShoulder, Joint::kLElbow, Joint::kLWrist);
    arm('R', Joint::kRShoulder, Joint::kRElbow, Joint::kRWrist);
  }
  return out;
}

Result<MocapSequence> markers_to_mocap(const MarkerSequence& m, const PluginGaitOptions& options) {
  Result<std::array<int, kJointCount>> named =
      assign_joints_by_name([idx = MarkerIndex(m)](std::string_view n) { return idx(n).value_or(-1); }, {});
  if (named && missing_joints(*named).empty()) {
    MocapSequence out;
    out.source = m.source;
    out.source.notes += std::string(out.source.notes.empty() ? "" : "; ") + "joints read by name";
    out.rate_hz = m.rate_hz;
    out.start_time_s = static_cast<double>(m.first_frame - 1) / m.rate_hz;
    out.resize(m.frame_count);
    for (int f = 0; f < m.frame_count; ++f)
      for (int j = 0; j < kJointCount; ++j) {
        const std::size_t k = m.at(f, (*named)[static_cast<std::size_t>(j)]);
        out.joint_in_world_m[MocapSequence::at(f, joint_at(j))] = m.position_m[k];
        out.valid[MocapSequence::at(f, joint_at(j))] = m.valid[k];
      }
    return out;
  }
  if (has_plugin_gait_markers(m)) return plugin_gait_joints(m, options);
  return Status(ErrorCode::kNotFound,
                m.source.path + ": cannot derive the canonical joints: neither joint centres named " +
                    (named ? missing_joints(*named) : std::string("?")) +
                    " nor a full-body Plug-in-Gait marker set (LASI, RASI, LPSI/RPSI, THI, KNE, TIB, ANK, SHO, ELB, WRA/WRB, head markers, C7, CLAV)");
}

}  // namespace mvalign
