#include <gtest/gtest.h>

#include "formats/calibration.hpp"

namespace mvalign {
namespace {

TEST(Qualisys, ConvertsOpenGlConventionAndSubpixels) {
  // A camera at (0, -3000, 1000) mm looking along +y (world), level: in Qualisys' OpenGL-style
  // convention its -z axis points along +y, +y up.
  const char* text = R"(<?xml version='1.0'?>
<calibration><cameras>
<camera active="1" serial="c1">
  <fov_video bottom="1079" left="0" right="1919" top="0"/>
  <transform r11="1" r12="0" r13="0" r21="0" r22="0" r23="1" r31="0" r32="-1" r33="0" x="0" y="-3000" z="1000"/>
  <intrinsic centerPointU="61440" centerPointV="34560" focalLengthU="64000" focalLengthV="64000" radialDistortion1="-0.1" radialDistortion2="0.05" radialDistortion3="0.0" tangentalDistortion1="0.001" tangentalDistortion2="0.002"/>
</camera>
</cameras></calibration>)";
  Result<CalibrationSet> set = parse_qualisys_qca(text, "q.qca.txt");
  ASSERT_TRUE(set) << set.status().message();
  ASSERT_EQ(set->cameras.size(), 1u);
  const CameraCalibration& c = set->cameras[0];
  EXPECT_EQ(c.name, "c1");
  EXPECT_EQ(c.intrinsics.width_px, 1920);
  EXPECT_DOUBLE_EQ(c.intrinsics.fx_px, 1000);
  EXPECT_DOUBLE_EQ(c.intrinsics.cx_px, 960);
  EXPECT_DOUBLE_EQ(c.intrinsics.distortion[2], 0.001);
  EXPECT_LT((c.centre_in_world() - Eigen::Vector3d(0, -3, 1)).norm(), 1e-12);
  // A point straight ahead (world +y) at camera height lands on the principal point, and a
  // point above it lands higher in the image (smaller v).
  Eigen::Vector2d px, above;
  ASSERT_TRUE(project(c, {0, 2, 1}, &px));
  EXPECT_NEAR(px.x(), 960, 1e-9);
  EXPECT_NEAR(px.y(), 540, 1e-9);
  ASSERT_TRUE(project(c, {0, 2, 1.5}, &above));
  EXPECT_LT(above.y(), 540);
  ASSERT_TRUE(project(c, {0.5, 2, 1}, &px));
  EXPECT_GT(px.x(), 960) << "world +x is image right for this camera";
}

TEST(Qualisys, MissingAttributesAreNamed) {
  Result<CalibrationSet> r = parse_qualisys_qca("<camera serial=\"c9\"><transform r11=\"1\"/></camera>", "m.qca.txt");
  ASSERT_FALSE(r);
  EXPECT_NE(r.status().message().find("camera c9: attribute r12"), std::string::npos) << r.status().message();
  EXPECT_FALSE(parse_qualisys_qca("<nothing/>", "n.qca.txt"));
}

TEST(Pose2SimToml, ReadsRodriguesAndMetres) {
  const char* text = R"([cam_01]
name = "cam01"
size = [ 1088.0, 1920.0,]
matrix = [ [ 1500.0, 0.0, 544.0,], [ 0.0, 1510.0, 960.0,], [ 0.0, 0.0, 1.0,],]
distortions = [ -0.04, 0.13, 0.0006, 0.0007,]
rotation = [ 0.0, 0.0, 1.5707963267948966,]
translation = [ 0.5, 1.0, 4.0,]
fisheye = false

[metadata]
adjusted = false
)";
  Result<CalibrationSet> set = parse_calibration_toml(text, "c.toml");
  ASSERT_TRUE(set) << set.status().message();
  ASSERT_EQ(set->cameras.size(), 1u);
  const CameraCalibration& c = set->cameras[0];
  EXPECT_EQ(c.intrinsics.height_px, 1920);
  EXPECT_DOUBLE_EQ(c.intrinsics.fy_px, 1510);
  EXPECT_LT((c.cam_from_world * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(0.5, 2.0, 4.0)).norm(), 1e-12);
  Result<CalibrationSet> bad = parse_calibration_toml("[cam_01]\nsize = [1, 2]\n", "b.toml");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.status().message().find("[cam_01].matrix"), std::string::npos) << bad.status().message();
}

TEST(Panoptic, ReadsCentimetresAndFiltersByType) {
  const char* text = R"({"cameras": [
   {"name": "00_00", "type": "hd", "resolution": [1920, 1080],
    "K": [[1600, 0, 950], [0, 1600, 540], [0, 0, 1]], "distCoef": [-0.2, 0.1, 0.001, 0.0, 0.0],
    "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [[10], [-20], [300]]},
   {"name": "01_01", "type": "vga", "resolution": [640, 480],
    "K": [[700, 0, 320], [0, 700, 240], [0, 0, 1]], "distCoef": [0, 0, 0, 0, 0],
    "R": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "t": [[0], [0], [100]]}]})";
  Result<CalibrationSet> all = parse_panoptic_calibration(text, "p.json");
  ASSERT_TRUE(all) << all.status().message();
  EXPECT_EQ(all->cameras.size(), 2u);
  Result<CalibrationSet> hd = parse_panoptic_calibration(text, "p.json", "hd");
  ASSERT_TRUE(hd);
  ASSERT_EQ(hd->cameras.size(), 1u);
  EXPECT_LT((hd->cameras[0].cam_from_world.translation - Eigen::Vector3d(0.1, -0.2, 3.0)).norm(), 1e-12);
  EXPECT_FALSE(parse_panoptic_calibration("{\"cameras\": [{\"name\": \"x\"}]}", "q.json"));
}

TEST(OpenCvYaml, RoundTripsThroughTheWriter) {
  CameraCalibration c;
  c.name = "cam";
  c.intrinsics = {1280, 720, 1000, 1001, 640.5, 359.5, {-0.1, 0.02, 0.001, 0.002, -0.003}};
  c.cam_from_world = Rigid3::from_matrix(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitY()).toRotationMatrix(), {0.1, 0.2, 3});
  c.has_pose = true;
  Result<CalibrationSet> set = parse_opencv_calibration(write_opencv_calibration(c), "cam.yml");
  ASSERT_TRUE(set) << set.status().message();
  const CameraCalibration& b = set->cameras.at(0);
  EXPECT_EQ(b.intrinsics.width_px, 1280);
  EXPECT_DOUBLE_EQ(b.intrinsics.fy_px, 1001);
  EXPECT_DOUBLE_EQ(b.intrinsics.distortion[4], -0.003);
  ASSERT_TRUE(b.has_pose);
  EXPECT_LT((b.cam_from_world.translation - c.cam_from_world.translation).norm(), 1e-12);
  EXPECT_LT(b.cam_from_world.rotation.angularDistance(c.cam_from_world.rotation), 1e-12);
  EXPECT_FALSE(parse_opencv_calibration("%YAML:1.0\nfoo: 1\n", "f.yml"));
  EXPECT_FALSE(parse_opencv_calibration("not yaml at all: [", "g.yml"));
}

TEST(OpenCvYaml, ReadsWhatFileStorageWritesIncludingWrappedData) {
  // Verbatim layout of cv::FileStorage output (OpenCV 4.6), data wrapped over two lines.
  const char* text = R"(%YAML:1.0
---
image_width: 1920
image_height: 1080
camera_matrix: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.4e+03, 0., 9.6e+02, 0., 1.4e+03, 5.4e+02, 0., 0., 1. ]
distortion_coefficients: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -1.0000000000000001e-01, 2.0000000000000000e-02, 0., 0.,
       1.0000000000000000e-03 ]
rvec: [ 0., 0., 0. ]   # Rodrigues
tvec:
   - 0.5
   - 1.0
   - 2.0
)";
  Result<CalibrationSet> set = parse_opencv_calibration(text, "fs.yml");
  ASSERT_TRUE(set) << set.status().message();
  const CameraCalibration& c = set->cameras.at(0);
  EXPECT_DOUBLE_EQ(c.intrinsics.fx_px, 1400);
  EXPECT_DOUBLE_EQ(c.intrinsics.cy_px, 540);
  EXPECT_DOUBLE_EQ(c.intrinsics.distortion[4], 0.001);
  ASSERT_TRUE(c.has_pose);
  EXPECT_LT((c.cam_from_world.translation - Eigen::Vector3d(0.5, 1.0, 2.0)).norm(), 1e-12);
  // Nested-list matrices (as other tools write) and errors that name the key.
  EXPECT_TRUE(parse_opencv_calibration("K: [[1000, 0, 640], [0, 1000, 360], [0, 0, 1]]\n", "k.yml"));
  Result<CalibrationSet> wrong = parse_opencv_calibration("camera_matrix: !!opencv-matrix\n  rows: 3\n  cols: 3\n  data: [1, 2]\n", "w.yml");
  ASSERT_FALSE(wrong);
  EXPECT_NE(wrong.status().message().find("camera_matrix is 3"), std::string::npos) << wrong.status().message();
  Result<CalibrationSet> xml = parse_opencv_calibration("<?xml version=\"1.0\"?><opencv_storage/>", "x.xml");
  ASSERT_FALSE(xml);
  EXPECT_NE(xml.status().message().find("YAML"), std::string::npos);
}

}  // namespace
}  // namespace mvalign
