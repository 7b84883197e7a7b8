#include <gtest/gtest.h>

#include "formats/c3d.hpp"
#include "test_markers.hpp"

namespace mvalign {
namespace {

void expect_same_markers(const MarkerSequence& a, const MarkerSequence& b, double tol_m) {
  ASSERT_EQ(a.names, b.names);
  ASSERT_EQ(a.frame_count, b.frame_count);
  EXPECT_DOUBLE_EQ(a.rate_hz, b.rate_hz);
  for (int f = 0; f < a.frame_count; ++f)
    for (int i = 0; i < a.marker_count(); ++i) {
      const std::size_t k = a.at(f, i);
      ASSERT_EQ(a.valid[k], b.valid[k]) << "frame " << f << " marker " << i;
      if (a.valid[k]) {
        EXPECT_LT((a.position_m[k] - b.position_m[k]).norm(), tol_m);
      }
    }
}

struct StorageCase { bool float_storage; const char* processor; double tol_m; };

class C3dRoundTrip : public ::testing::TestWithParam<StorageCase> {};

TEST_P(C3dRoundTrip, WritesAndReadsBack) {
  const StorageCase c = GetParam();
  const MarkerSequence m = testing::moving_markers();
  const std::string bytes = write_c3d(m, {.float_storage = c.float_storage, .integer_scale_mm = 0.1, .processor = c.processor});
  Result<C3dFile> f = parse_c3d(bytes, "roundtrip.c3d");
  ASSERT_TRUE(f) << f.status().message();
  EXPECT_EQ(f->processor, c.processor);
  EXPECT_EQ(f->float_storage, c.float_storage);
  EXPECT_EQ(f->markers.source.units, "mm");
  expect_same_markers(m, f->markers, c.tol_m);
  // Residuals survive at the resolution of the residual byte.
  const std::size_t k = m.at(0, 2);
  EXPECT_NEAR(f->markers.residual_m[k], m.residual_m[k], c.float_storage ? 1e-3 : 1e-4);
}

INSTANTIATE_TEST_SUITE_P(Storage, C3dRoundTrip,
                         ::testing::Values(StorageCase{true, "intel", 1e-6}, StorageCase{false, "intel", 1e-4},
                                           StorageCase{true, "dec", 1e-6}, StorageCase{false, "dec", 1e-4},
                                           StorageCase{true, "mips", 1e-6}, StorageCase{false, "mips", 1e-4}));

TEST(C3d, ParametersAreExposedByGroupAndName) {
  const std::string bytes = write_c3d(testing::moving_markers(5, 2));
  Result<C3dFile> f = parse_c3d(bytes, "p.c3d");
  ASSERT_TRUE(f);
  ASSERT_TRUE(f->parameters.count("POINT:LABELS"));
  EXPECT_EQ(f->parameters.at("POINT:LABELS").strings, (std::vector<std::string>{"M1", "M2"}));
  EXPECT_EQ(f->parameters.at("POINT:RATE").numbers.at(0), 100);
}

TEST(C3d, TruncatedDataIsAnErrorUnlessAllowed) {
  std::string bytes = write_c3d(testing::moving_markers(20, 3));
  bytes.resize(bytes.size() - 700);  // lose the last frames
  Result<C3dFile> strict = parse_c3d(bytes, "cut.c3d");
  ASSERT_FALSE(strict);
  EXPECT_NE(strict.status().message().find("cut.c3d: truncated"), std::string::npos) << strict.status().message();
  Result<C3dFile> lenient = parse_c3d(bytes, "cut.c3d", {.allow_truncated = true});
  ASSERT_TRUE(lenient);
  EXPECT_LT(lenient->markers.frame_count, 20);
  EXPECT_GT(lenient->markers.frame_count, 0);
  ASSERT_EQ(lenient->markers.source.warnings.size(), 1u);
}

TEST(C3d, RejectsWhatIsNotC3d) {
  EXPECT_FALSE(parse_c3d("short", "a.c3d"));
  std::string bytes(1024, '\0');
  Result<C3dFile> r = parse_c3d(bytes, "zeros.c3d");
  ASSERT_FALSE(r);
  EXPECT_NE(r.status().message().find("0x50"), std::string::npos);
  bytes = write_c3d(testing::moving_markers(3, 1));
  bytes[512 + 3] = 99;  // processor type
  r = parse_c3d(bytes, "proc.c3d");
  ASSERT_FALSE(r);
  EXPECT_NE(r.status().message().find("processor"), std::string::npos);
}

}  // namespace
}  // namespace mvalign
