// Bad input gets a clear error naming what and where, and never a crash: the committed corpus
// of broken files, every truncation of valid files, and seeded random corruption.
#include <gtest/gtest.h>

#include <filesystem>
#include <functional>
#include <map>
#include <random>

#include "app/sample_session.hpp"
#include "formats/c3d.hpp"
#include "formats/calibration.hpp"
#include "formats/bvh.hpp"
#include "formats/file_bytes.hpp"
#include "formats/keypoints_csv.hpp"
#include "formats/openpose_json.hpp"
#include "formats/point_csv.hpp"
#include "formats/text/toml.hpp"
#include "formats/trc.hpp"

namespace mvalign {
namespace {

namespace fs = std::filesystem;

// Every parser as bytes -> Status, keyed by the file kinds of the corpus.
using Parser = std::function<Status(std::string_view)>;
const std::map<std::string, Parser>& parsers() {
  static const std::map<std::string, Parser> kParsers = {
      {"c3d", [](std::string_view b) { return parse_c3d(b, "x.c3d").status(); }},
      {"bvh", [](std::string_view b) {
         Result<BvhFile> f = parse_bvh(b, "x.bvh");
         return f ? bvh_to_mocap(*f, "x.bvh").status() : f.status();
       }},
      {"trc", [](std::string_view b) { return parse_trc(b, "x.trc").status(); }},
      {"points_csv", [](std::string_view b) { return parse_point_csv(b, "x.csv").status(); }},
      {"keypoints_csv", [](std::string_view b) { return parse_keypoints_csv(b, "x.csv").status(); }},
      {"openpose", [](std::string_view b) { return parse_openpose_frame(b, "x.json").status(); }},
      {"toml", [](std::string_view b) { return parse_calibration_toml(b, "x.toml").status(); }},
      {"qca", [](std::string_view b) { return parse_qualisys_qca(b, "x.qca.txt").status(); }},
      {"panoptic", [](std::string_view b) { return parse_panoptic_calibration(b, "x.json").status(); }},
      {"opencv", [](std::string_view b) { return parse_opencv_calibration(b, "x.yml").status(); }},
  };
  return kParsers;
}

std::string parser_for(const fs::path& p) {
  const std::string name = p.filename().string();
  if (name.ends_with(".c3d")) return "c3d";
  if (name.ends_with(".bvh")) return "bvh";
  if (name.ends_with(".trc")) return "trc";
  if (name.ends_with("_points.csv")) return "points_csv";
  if (name.ends_with(".csv")) return "keypoints_csv";
  if (name.ends_with("_openpose.json")) return "openpose";
  if (name.ends_with("_panoptic.json")) return "panoptic";
  if (name.ends_with(".toml")) return "toml";
  if (name.ends_with(".qca.txt")) return "qca";
  if (name.ends_with(".yml")) return "opencv";
  return "";
}

TEST(Robustness, EveryBrokenFileGivesAClearError) {
  const fs::path dir = fs::path(MVALIGN_TEST_DATA) / "broken";
  int checked = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".md") continue;
    const std::string kind = parser_for(e.path());
    ASSERT_FALSE(kind.empty()) << e.path() << " has no parser: name it by kind";
    Result<std::string> bytes = read_file_bytes(e.path());
    ASSERT_TRUE(bytes);
    const Status st = parsers().at(kind)(*bytes);
    EXPECT_FALSE(st.is_ok()) << e.path().filename() << " was accepted";
    EXPECT_GT(st.message().size(), 10u) << e.path().filename();
    EXPECT_NE(st.message().find("x."), std::string::npos) << "error names the file: " << st.message();
    ++checked;
  }
  EXPECT_GE(checked, 18);
}

// Valid samples of every format, from the writers.
std::map<std::string, std::string> valid_samples() {
  const MarkerSequence m = joints_as_markers(app::sample_performance(0.3, 100));
  KeypointSequence k;
  k.rate_hz = 30;
  for (int r = 0; r < 5; ++r) {
    k.frame_index.push_back(r);
    k.person_count.push_back(1);
    for (int j = 0; j < kJointCount; ++j) k.keypoints.push_back({10.0f * j, 5.0f * r, 0.8f});
  }
  return {
      {"c3d", write_c3d(m)},
      {"trc", write_trc(m, "x.trc")},
      {"points_csv", write_point_csv(m)},
      {"keypoints_csv", write_keypoints_csv(k)},
      {"opencv", write_opencv_calibration(app::sample_camera())},
      {"openpose", R"({"version":1.3,"people":[{"person_id":[-1],"pose_keypoints_2d":[1,2,0.5,3,4,0.6]}]})"},
      {"toml", "[cam_01]\nname = \"c\"\nsize = [ 10.0, 20.0,]\nmatrix = [ [ 5.0, 0.0, 5.0,], [ 0.0, 5.0, 10.0,], [ 0.0, 0.0, 1.0,],]\n"
               "distortions = [ 0.0, 0.0, 0.0, 0.0,]\nrotation = [ 0.1, 0.2, 0.3,]\ntranslation = [ 1.0, 2.0, 3.0,]\n"},
      {"qca", "<camera serial=\"c\"><fov_video bottom=\"9\" right=\"9\"/><transform r11=\"1\" r12=\"0\" r13=\"0\" r21=\"0\" r22=\"1\" r23=\"0\" "
              "r31=\"0\" r32=\"0\" r33=\"1\" x=\"1\" y=\"2\" z=\"3\"/><intrinsic focalLengthU=\"640\" focalLengthV=\"640\" centerPointU=\"320\" "
              "centerPointV=\"320\" radialDistortion1=\"0\" radialDistortion2=\"0\" tangentalDistortion1=\"0\" tangentalDistortion2=\"0\"/></camera>"},
  };
}

TEST(Robustness, ValidSamplesParse) {
  for (const auto& [kind, bytes] : valid_samples()) EXPECT_TRUE(parsers().at(kind)(bytes).is_ok()) << kind << ": " << parsers().at(kind)(bytes).message();
}

TEST(Robustness, TruncationsNeverCrashAndBinaryOnesFail) {
  for (const auto& [kind, bytes] : valid_samples()) {
    const std::size_t step = std::max<std::size_t>(1, bytes.size() / 400);
    for (std::size_t n = 0; n < bytes.size(); n += step) {
      const Status st = parsers().at(kind)(std::string_view(bytes).substr(0, n));
      if (!st.is_ok()) {
        EXPECT_FALSE(st.message().empty());
      }
      // C3D pads to whole 512-byte blocks: cutting into the frames must fail.
      if (kind == "c3d" && n < bytes.size() - 512) {
        EXPECT_FALSE(st.is_ok()) << "c3d cut at " << n;
      }
    }
  }
}

TEST(Robustness, RandomCorruptionNeverCrashes) {
  std::mt19937 rng(2026);
  for (const auto& [kind, bytes] : valid_samples()) {
    for (int trial = 0; trial < 400; ++trial) {
      std::string b = bytes;
      const int edits = 1 + static_cast<int>(rng() % 6);
      for (int i = 0; i < edits; ++i) {
        const std::size_t at = rng() % b.size();
        switch (rng() % 3) {
          case 0: b[at] = static_cast<char>(rng()); break;                 // flip a byte
          case 1: b.erase(at, 1 + rng() % 16); break;                      // delete a run
          default: b.insert(at, std::string(1 + rng() % 8, static_cast<char>(rng()))); // insert junk
        }
        if (b.empty()) b = "x";
      }
      const Status st = parsers().at(kind)(b);
      if (!st.is_ok()) {
        EXPECT_FALSE(st.message().empty()) << kind;
      }
    }
    for (int trial = 0; trial < 50; ++trial) {
      std::string junk(rng() % 2048, '\0');
      for (char& c : junk) c = static_cast<char>(rng());
      (void)parsers().at(kind)(junk);
    }
  }
}

}  // namespace
}  // namespace mvalign
