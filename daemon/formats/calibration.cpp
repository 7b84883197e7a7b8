#include "formats/calibration.hpp"

#include <cmath>
#include <map>
#include <cstdio>
#include <optional>

#include "core/numeric.hpp"
#include "formats/file_bytes.hpp"
#include "formats/text/delimited.hpp"
#include "formats/text/json.hpp"
#include "formats/text/toml.hpp"
#include "formats/text/yaml_lite.hpp"

namespace mvalign {

const CameraCalibration* CalibrationSet::find(std::string_view name) const {
  for (const auto& c : cameras)
    if (c.name == name) return &c;
  return nullptr;
}

namespace {

Eigen::Matrix3d rodrigues(const Eigen::Vector3d& r) {
  const double angle = r.norm();
  if (angle < 1e-15) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, r / angle).toRotationMatrix();
}

bool is_rotation(const Eigen::Matrix3d& R) {
  return (R * R.transpose() - Eigen::Matrix3d::Identity()).norm() < 1e-3 && std::abs(R.determinant() - 1) < 1e-3;
}

// ---- Qualisys ----------------------------------------------------------------------------

// key="value" attributes of the XML start tag that begins at `tag` (bounded by the next '>').
std::map<std::string, std::string> attributes(std::string_view text, std::size_t tag) {
  std::map<std::string, std::string> out;
  const std::size_t end = text.find('>', tag);
  const std::string_view t = text.substr(tag, end == std::string_view::npos ? std::string_view::npos : end - tag);
  std::size_t p = t.find(' ');
  while (p != std::string_view::npos && p < t.size()) {
    const std::size_t eq = t.find('=', p);
    if (eq == std::string_view::npos) break;
    const std::size_t q1 = t.find_first_of("\"'", eq);
    if (q1 == std::string_view::npos) break;
    const std::size_t q2 = t.find(t[q1], q1 + 1);
    if (q2 == std::string_view::npos) break;
    out[std::string(text::trim(t.substr(p, eq - p)))] = std::string(t.substr(q1 + 1, q2 - q1 - 1));
    p = q2 + 1;
  }
  return out;
}

}  // namespace

Result<CalibrationSet> parse_qualisys_qca(std::string_view text, std::string_view name) {
  const std::string where(name);
  CalibrationSet set;
  set.path = where;
  set.format = "qualisys";
  set.notes = "Qualisys: centre mm -> m, R = diag(1,-1,-1) r, intrinsics / 64";
  std::size_t pos = 0;
  while ((pos = text.find("<camera ", pos)) != std::string_view::npos) {
    const std::size_t end = std::min(text.find("</camera>", pos), text.size());
    const std::string_view cam = text.substr(pos, end - pos);
    auto attr_of = [&](std::string_view tagname) {
      const std::size_t t = cam.find(tagname);
      return t == std::string_view::npos ? std::map<std::string, std::string>() : attributes(cam, t);
    };
    const auto camera_attr = attributes(cam, 0);
    const auto tr = attr_of("<transform "), in = attr_of("<intrinsic "), fov = attr_of("<fov_video ");
    const std::string label = camera_attr.count("serial") ? camera_attr.at("serial") : "camera" + std::to_string(set.cameras.size() + 1);
    auto num = [&](const std::map<std::string, std::string>& a, const char* key, double* out) -> Status {
      auto it = a.find(key);
      if (it == a.end() || !text::parse_double(it->second, out) || !std::isfinite(*out))
        return parse_error(where + ": camera " + label + ": attribute " + key + " missing or not a number");
      return Status::ok();
    };
    Eigen::Matrix3d r;
    Eigen::Vector3d c;
    const char* rk[] = {"r11", "r12", "r13", "r21", "r22", "r23", "r31", "r32", "r33"};
    for (int i = 0; i < 9; ++i) MVALIGN_RETURN_IF_ERROR(num(tr, rk[i], &r(i / 3, i % 3)));
    MVALIGN_RETURN_IF_ERROR(num(tr, "x", &c.x()));
    MVALIGN_RETURN_IF_ERROR(num(tr, "y", &c.y()));
    MVALIGN_RETURN_IF_ERROR(num(tr, "z", &c.z()));
    CameraCalibration cc;
    cc.name = label;
    const Eigen::Matrix3d R = Eigen::Vector3d(1, -1, -1).asDiagonal() * r;
    if (!is_rotation(R)) return parse_error(where + ": camera " + label + ": r11..r33 is not a rotation");
    const Eigen::Vector3d centre_m = c / 1000.0;
    cc.cam_from_world = Rigid3::from_matrix(R, -R * centre_m);
    cc.has_pose = true;
    Intrinsics& k = cc.intrinsics;
    double fu, fv, cu, cv, k1, k2, k3 = 0, p1, p2;
    MVALIGN_RETURN_IF_ERROR(num(in, "focalLengthU", &fu));
    MVALIGN_RETURN_IF_ERROR(num(in, "focalLengthV", &fv));
    MVALIGN_RETURN_IF_ERROR(num(in, "centerPointU", &cu));
    MVALIGN_RETURN_IF_ERROR(num(in, "centerPointV", &cv));
    MVALIGN_RETURN_IF_ERROR(num(in, "radialDistortion1", &k1));
    MVALIGN_RETURN_IF_ERROR(num(in, "radialDistortion2", &k2));
    if (in.count("radialDistortion3")) MVALIGN_RETURN_IF_ERROR(num(in, "radialDistortion3", &k3));
    MVALIGN_RETURN_IF_ERROR(num(in, "tangentalDistortion1", &p1));
    MVALIGN_RETURN_IF_ERROR(num(in, "tangentalDistortion2", &p2));
    constexpr double kSubpixel = 64.0;
    k.fx_px = fu / kSubpixel;
    k.fy_px = fv / kSubpixel;
    k.cx_px = cu / kSubpixel;
    k.cy_px = cv / kSubpixel;
    k.distortion = {k1, k2, p1, p2, k3};
    double right = 0, bottom = 0;
    if (num(fov, "right", &right) && num(fov, "bottom", &bottom)) {
      k.width_px = to_integer<int>(right, 0, 1e6).value_or(-1) + 1;
      k.height_px = to_integer<int>(bottom, 0, 1e6).value_or(-1) + 1;
    }
    if (!(k.fx_px > 0 && k.fy_px > 0)) return parse_error(where + ": camera " + label + ": focal length is not positive");
    set.cameras.push_back(cc);
    pos = end;
  }
  if (set.cameras.empty()) return parse_error(where + ": no <camera> elements: not a Qualisys calibration");
  return set;
}

namespace {

// ---- JSON/TOML helpers ------------------------------------------------------------------

Status numbers(const json::Value* v, std::size_t n, double* out, const std::string& what) {
  if (!v || !v->is_array()) return parse_error(what + " is missing or not an array");
  std::vector<double> flat;
  for (const auto& x : v->array()) {
    if (x.is_array()) {
      for (const auto& y : x.array()) {
        if (!y.is_number()) return parse_error(what + " holds a non-number");
        flat.push_back(y.number());
      }
    } else if (x.is_number()) {
      flat.push_back(x.number());
    } else {
      return parse_error(what + " holds a non-number");
    }
  }
  if (flat.size() != n) return parse_error(what + " has " + std::to_string(flat.size()) + " numbers, expected " + std::to_string(n));
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(flat[i])) return parse_error(what + " holds a non-finite number");
    out[i] = flat[i];
  }
  return Status::ok();
}

Status intrinsics_from_matrix(const double* K, Intrinsics* in, const std::string& what) {
  in->fx_px = K[0];
  in->fy_px = K[4];
  in->cx_px = K[2];
  in->cy_px = K[5];
  if (!(in->fx_px > 0 && in->fy_px > 0)) return parse_error(what + ": focal length is not positive");
  return Status::ok();
}

}  // namespace

Result<CalibrationSet> parse_calibration_toml(std::string_view text, std::string_view name) {
  const std::string where(name);
  Result<json::Value> doc = toml::parse(text);
  if (!doc) return doc.status().with_context(where);
  CalibrationSet set;
  set.path = where;
  set.format = "toml";
  set.notes = "Pose2Sim/Anipose: rotation is Rodrigues cam_from_world, translation in m";
  for (const auto& [key, table] : doc->members()) {
    if (!table.is_object() || key == "metadata") continue;
    const std::string what = where + ": [" + key + "]";
    CameraCalibration cc;
    const json::Value* n = table.find("name");
    cc.name = n && n->is_string() ? n->string() : key;
    double size[2], K[9], r[3], t[3];
    MVALIGN_RETURN_IF_ERROR(numbers(table.find("size"), 2, size, what + ".size"));
    MVALIGN_RETURN_IF_ERROR(numbers(table.find("matrix"), 9, K, what + ".matrix"));
    MVALIGN_RETURN_IF_ERROR(numbers(table.find("rotation"), 3, r, what + ".rotation"));
    MVALIGN_RETURN_IF_ERROR(numbers(table.find("translation"), 3, t, what + ".translation"));
    const json::Value* d = table.find("distortions");
    if (!d || !d->is_array()) return parse_error(what + ".distortions is missing");
    const std::size_t nd = d->array().size();
    if (nd != 4 && nd != 5) return parse_error(what + ".distortions has " + std::to_string(nd) + " numbers, expected 4 or 5");
    double dist[5] = {0, 0, 0, 0, 0};
    MVALIGN_RETURN_IF_ERROR(numbers(d, nd, dist, what + ".distortions"));
    if (const json::Value* fe = table.find("fisheye"); fe && fe->type() == json::Value::Type::kBool && fe->boolean())
      return Status(ErrorCode::kUnsupported, what + ": fisheye cameras are not supported");
    cc.intrinsics.width_px = to_integer<int>(size[0], 0, 1e6).value_or(0);
    cc.intrinsics.height_px = to_integer<int>(size[1], 0, 1e6).value_or(0);
    MVALIGN_RETURN_IF_ERROR(intrinsics_from_matrix(K, &cc.intrinsics, what));
    cc.intrinsics.distortion = {dist[0], dist[1], dist[2], dist[3], dist[4]};
    cc.cam_from_world = Rigid3::from_matrix(rodrigues({r[0], r[1], r[2]}), {t[0], t[1], t[2]});
    cc.has_pose = true;
    set.cameras.push_back(cc);
  }
  if (set.cameras.empty()) return parse_error(where + ": no camera tables");
  return set;
}

Result<CalibrationSet> parse_panoptic_calibration(std::string_view text, std::string_view name, std::string_view camera_type) {
  const std::string where(name);
  Result<json::Value> cameras = json::parse_array_member(text, where, "cameras", "a Panoptic calibration");
  if (!cameras) return cameras.status();
  const json::Value* cams = &*cameras;
  CalibrationSet set;
  set.path = where;
  set.format = "panoptic";
  set.notes = "Panoptic: t cm -> m; world frame of the Panoptic dome (y down)";
  for (std::size_t i = 0; i < cams->array().size(); ++i) {
    const json::Value& c = cams->array()[i];
    const std::string what = where + ": cameras[" + std::to_string(i) + "]";
    const json::Value* type = c.find("type");
    if (!camera_type.empty() && (!type || !type->is_string() || type->string() != camera_type)) continue;
    CameraCalibration cc;
    const json::Value* n = c.find("name");
    cc.name = n && n->is_string() ? n->string() : std::to_string(i);
    double res[2], K[9], d[5], R[9], t[3];
    MVALIGN_RETURN_IF_ERROR(numbers(c.find("resolution"), 2, res, what + ".resolution"));
    MVALIGN_RETURN_IF_ERROR(numbers(c.find("K"), 9, K, what + ".K"));
    MVALIGN_RETURN_IF_ERROR(numbers(c.find("distCoef"), 5, d, what + ".distCoef"));
    MVALIGN_RETURN_IF_ERROR(numbers(c.find("R"), 9, R, what + ".R"));
    MVALIGN_RETURN_IF_ERROR(numbers(c.find("t"), 3, t, what + ".t"));
    cc.intrinsics.width_px = to_integer<int>(res[0], 0, 1e6).value_or(0);
    cc.intrinsics.height_px = to_integer<int>(res[1], 0, 1e6).value_or(0);
    MVALIGN_RETURN_IF_ERROR(intrinsics_from_matrix(K, &cc.intrinsics, what));
    cc.intrinsics.distortion = {d[0], d[1], d[2], d[3], d[4]};
    const Eigen::Matrix3d Rm = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R);
    if (!is_rotation(Rm)) return parse_error(what + ".R is not a rotation");
    cc.cam_from_world = Rigid3::from_matrix(Rm, Eigen::Vector3d(t[0], t[1], t[2]) / 100.0);
    cc.has_pose = true;
    set.cameras.push_back(cc);
  }
  if (set.cameras.empty()) return parse_error(where + ": no cameras" + (camera_type.empty() ? "" : " of type " + std::string(camera_type)));
  return set;
}

namespace {

// All numbers of a matrix node: an OpenCV matrix mapping {rows, cols, dt, data: [...]}, or a
// plain (possibly nested) sequence.
Status matrix_numbers(const json::Value* v, std::vector<double>* out, const std::string& what) {
  if (v && v->is_object()) {
    const json::Value* data = v->find("data");
    if (!data) return parse_error(what + " has no data");
    MVALIGN_RETURN_IF_ERROR(matrix_numbers(data, out, what));
    const json::Value* rows = v->find("rows");
    const json::Value* cols = v->find("cols");
    if (rows && cols && rows->is_number() && cols->is_number() &&
        rows->number() * cols->number() != static_cast<double>(out->size()))
      return parse_error(what + " is " + std::to_string(rows->number()) + " x " + std::to_string(cols->number()) +
                         " but holds " + std::to_string(out->size()) + " numbers");
    return Status::ok();
  }
  if (!v || !v->is_array()) return parse_error(what + " is not a matrix");
  for (const auto& x : v->array()) {
    if (x.is_array()) {
      MVALIGN_RETURN_IF_ERROR(matrix_numbers(&x, out, what));
    } else if (x.is_number() && std::isfinite(x.number())) {
      out->push_back(x.number());
    } else {
      return parse_error(what + " holds something other than a finite number");
    }
  }
  return Status::ok();
}

const json::Value* first_of(const json::Value& doc, std::initializer_list<const char*> keys, std::string* found) {
  for (const char* k : keys)
    if (const json::Value* v = doc.find(k)) {
      *found = k;
      return v;
    }
  return nullptr;
}

}  // namespace

Result<CalibrationSet> parse_opencv_calibration(std::string_view text, std::string_view name) {
  const std::string where(name);
  if (text::trim(text).starts_with("<"))
    return Status(ErrorCode::kUnsupported, where + ": OpenCV XML calibrations are not read; save it as YAML");
  Result<json::Value> doc = yaml::parse(text);
  if (!doc) return doc.status().with_context(where);
  if (!doc->is_object()) return parse_error(where + ": not a YAML mapping");
  CalibrationSet set;
  set.path = where;
  set.format = "opencv";
  set.notes = "OpenCV YAML; T taken in metres";
  CameraCalibration cc;
  cc.name = std::filesystem::path(where).stem().string();
  std::string key;
  std::vector<double> K;
  const json::Value* kv = first_of(*doc, {"camera_matrix", "cameraMatrix", "K", "M"}, &key);
  if (!kv) return parse_error(where + ": no camera_matrix (also tried cameraMatrix, K, M)");
  MVALIGN_RETURN_IF_ERROR(matrix_numbers(kv, &K, where + ": " + key));
  if (K.size() != 9) return parse_error(where + ": " + key + " has " + std::to_string(K.size()) + " numbers, expected 9");
  MVALIGN_RETURN_IF_ERROR(intrinsics_from_matrix(K.data(), &cc.intrinsics, where));
  if (const json::Value* dv = first_of(*doc, {"distortion_coefficients", "dist_coeffs", "distCoeffs", "D"}, &key)) {
    std::vector<double> D;
    MVALIGN_RETURN_IF_ERROR(matrix_numbers(dv, &D, where + ": " + key));
    if (D.size() < 4 || D.size() > 14) return parse_error(where + ": " + key + " has " + std::to_string(D.size()) + " coefficients");
    if (D.size() > 5) set.notes += "; distortion terms beyond k3 ignored";
    for (std::size_t i = 0; i < std::min<std::size_t>(5, D.size()); ++i) cc.intrinsics.distortion[i] = D[i];
  }
  auto int_of = [&](const char* k) -> std::optional<int> {
    const json::Value* v = doc->find(k);
    return v && v->is_number() ? to_integer<int>(v->number(), 0, 1e6) : std::nullopt;
  };
  if (auto w = int_of("image_width"), h = int_of("image_height"); w && h) {
    cc.intrinsics.width_px = *w;
    cc.intrinsics.height_px = *h;
  } else if (const json::Value* sz = first_of(*doc, {"image_size", "imageSize"}, &key)) {
    std::vector<double> wh;
    MVALIGN_RETURN_IF_ERROR(matrix_numbers(sz, &wh, where + ": " + key));
    if (wh.size() != 2) return parse_error(where + ": " + key + " must hold width and height");
    cc.intrinsics.width_px = to_integer<int>(wh[0], 0, 1e6).value_or(0);
    cc.intrinsics.height_px = to_integer<int>(wh[1], 0, 1e6).value_or(0);
  }
  std::string rkey, tkey;
  const json::Value* rv = first_of(*doc, {"R", "rotation_matrix", "rvec", "rotation"}, &rkey);
  const json::Value* tv = first_of(*doc, {"T", "t", "tvec", "translation"}, &tkey);
  if (rv && tv) {
    std::vector<double> R, T;
    MVALIGN_RETURN_IF_ERROR(matrix_numbers(rv, &R, where + ": " + rkey));
    MVALIGN_RETURN_IF_ERROR(matrix_numbers(tv, &T, where + ": " + tkey));
    if (T.size() != 3) return parse_error(where + ": " + tkey + " must have 3 numbers");
    Eigen::Matrix3d Rm;
    if (R.size() == 3) Rm = rodrigues({R[0], R[1], R[2]});
    else if (R.size() == 9) Rm = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(R.data());
    else return parse_error(where + ": " + rkey + " must be 3 (Rodrigues) or 9 numbers");
    if (!is_rotation(Rm)) return parse_error(where + ": " + rkey + " is not a rotation");
    cc.cam_from_world = Rigid3::from_matrix(Rm, {T[0], T[1], T[2]});
    cc.has_pose = true;
  }
  set.cameras.push_back(cc);
  return set;
}

Result<CalibrationSet> read_calibration(const std::filesystem::path& path) {
  Result<std::string> text = read_file_bytes(path, 256u << 20);
  if (!text) return text.status();
  const std::string ext = file_kind_extension(path);
  if (ext == "qca.txt") return parse_qualisys_qca(*text, path.string());
  if (ext == "toml") return parse_calibration_toml(*text, path.string());
  if (ext == "json") return parse_panoptic_calibration(*text, path.string());
  if (ext == "yml" || ext == "yaml" || ext == "xml") return parse_opencv_calibration(*text, path.string());
  return Status(ErrorCode::kUnsupported, path.string() + ": unknown calibration format '." + ext +
                                             "' (expected .qca.txt, .toml, .json, .yml/.yaml/.xml)");
}

namespace {

std::string opencv_matrix(const char* name, int rows, int cols, const double* data) {
  std::string out = std::string(name) + ": !!opencv-matrix\n   rows: " + std::to_string(rows) + "\n   cols: " +
                    std::to_string(cols) + "\n   dt: d\n   data: [ ";
  char buf[40];
  for (int i = 0; i < rows * cols; ++i) {
    std::snprintf(buf, sizeof buf, "%s%.17g", i ? ", " : "", data[i]);
    out += buf;
  }
  return out + " ]\n";
}

}  // namespace

std::string write_opencv_calibration(const CameraCalibration& camera) {
  const Intrinsics& in = camera.intrinsics;
  std::string out = "%YAML:1.0\n---\n";
  out += "image_width: " + std::to_string(in.width_px) + "\nimage_height: " + std::to_string(in.height_px) + "\n";
  const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> K = in.K();
  out += opencv_matrix("camera_matrix", 3, 3, K.data());
  out += opencv_matrix("distortion_coefficients", 1, 5, in.distortion.data());
  if (camera.has_pose) {
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R = camera.cam_from_world.rotation.toRotationMatrix();
    out += opencv_matrix("R", 3, 3, R.data());
    out += opencv_matrix("T", 3, 1, camera.cam_from_world.translation.data());
  }
  return out;
}

}  // namespace mvalign
