#include <gtest/gtest.h>

#include "formats/point_csv.hpp"
#include "formats/trc.hpp"
#include "test_markers.hpp"

namespace mvalign {
namespace {

void expect_near_markers(const MarkerSequence& a, const MarkerSequence& b) {
  ASSERT_EQ(a.names, b.names);
  ASSERT_EQ(a.frame_count, b.frame_count);
  EXPECT_NEAR(a.rate_hz, b.rate_hz, 1e-6);
  for (std::size_t k = 0; k < a.valid.size(); ++k) {
    ASSERT_EQ(a.valid[k], b.valid[k]) << k;
    if (a.valid[k]) {
      EXPECT_LT((a.position_m[k] - b.position_m[k]).norm(), 1e-5);
    }
  }
}

TEST(Trc, RoundTripKeepsGapsAndUnits) {
  const MarkerSequence m = testing::moving_markers();
  Result<MarkerSequence> back = parse_trc(write_trc(m, "x.trc"), "x.trc");
  ASSERT_TRUE(back) << back.status().message();
  EXPECT_EQ(back->source.units, "m");
  EXPECT_EQ(back->source.up_axis, "Z");
  expect_near_markers(m, *back);
}

TEST(Trc, ConvertsYUpMillimetres) {
  const std::string text =
      "PathFileType\t4\t(X/Y/Z)\ty.trc\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n"
      "60\t60\t2\t2\tmm\t60\t1\t2\n"
      "Frame#\tTime\tHead\t\t\tFoot\t\t\n"
      "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n"
      "1\t0\t10\t1700\t20\t0\t50\t0\n"
      "2\t0.0167\t11\t1701\t21\t\t\t\n";
  Result<MarkerSequence> m = parse_trc(text, "y.trc");
  ASSERT_TRUE(m) << m.status().message();
  EXPECT_EQ(m->source.up_axis, "Y");
  EXPECT_EQ(m->source.units, "mm");
  // Y up -> Z up by a cyclic permutation: (x, y, z) -> (z, x, y).
  EXPECT_LT((m->position_m[m->at(0, 0)] - Eigen::Vector3d(0.020, 0.010, 1.700)).norm(), 1e-12);
  EXPECT_FALSE(m->valid[m->at(1, 1)]);
}

TEST(Trc, ErrorsNameLineAndColumn) {
  Result<MarkerSequence> r = parse_trc("PathFileType\t4\nDataRate\nx\nFrame#\tTime\tA\t\t\n\t\tX1\tY1\tZ1\n1\t0\t1\t2\tthree\n", "e.trc");
  ASSERT_FALSE(r);
  EXPECT_NE(r.status().message().find("e.trc:3"), std::string::npos) << r.status().message();  // no DataRate
  EXPECT_FALSE(parse_trc("hello", "h.trc"));
}

TEST(PointCsv, RoundTripAndHeaderChecks) {
  const MarkerSequence m = testing::moving_markers();
  Result<MarkerSequence> back = parse_point_csv(write_point_csv(m), "x.csv");
  ASSERT_TRUE(back) << back.status().message();
  expect_near_markers(m, *back);
  Result<MarkerSequence> bad = parse_point_csv("time_s,A_x,A_y,B_z\n0,1,2,3\n", "b.csv");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.status().message().find("b.csv:1"), std::string::npos);
  Result<MarkerSequence> no_rate = parse_point_csv("frame,A_x,A_y,A_z\n0,1,2,3\n1,1,2,3\n", "n.csv");
  ASSERT_FALSE(no_rate);
  EXPECT_NE(no_rate.status().message().find("rate"), std::string::npos);
  EXPECT_TRUE(parse_point_csv("# rate_hz: 50\n# units: mm\nframe,A_x,A_y,A_z\n0,1,2,3\n1,1,2,3\n", "r.csv"));
}

}  // namespace
}  // namespace mvalign
