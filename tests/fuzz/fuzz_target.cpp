// libFuzzer entry points, one binary per parser (selected by MVALIGN_FUZZ_<NAME>). Every input
// must give a value or a Status: a crash, a sanitizer report or an uncaught exception is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "formats/bvh.hpp"
#include "formats/c3d.hpp"
#include "formats/calibration.hpp"
#include "formats/keypoints_csv.hpp"
#include "formats/mcap.hpp"
#include "formats/openpose_json.hpp"
#include "formats/plugin_gait.hpp"
#include "formats/point_csv.hpp"
#include "formats/text/json.hpp"
#include "formats/text/toml.hpp"
#include "formats/trc.hpp"
#include "io/wire/envelope_codec.hpp"
#if defined(MVALIGN_FUZZ_SYNCBOX)
#include "core/sb_box.h"  // the firmware's (firmware/core)
#include "io/syncbox/syncbox_decoder.hpp"
#endif

using namespace mvalign;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
#if defined(MVALIGN_FUZZ_C3D)
  if (Result<C3dFile> f = parse_c3d(bytes, "fuzz.c3d", {.allow_truncated = true})) (void)markers_to_mocap(f->markers);
#elif defined(MVALIGN_FUZZ_BVH)
  if (Result<BvhFile> f = parse_bvh(bytes, "fuzz.bvh"); f && f->frame_count < 2000) (void)bvh_to_mocap(*f, "fuzz.bvh");
#elif defined(MVALIGN_FUZZ_TRC)
  if (Result<MarkerSequence> m = parse_trc(bytes, "fuzz.trc")) (void)markers_to_mocap(*m);
#elif defined(MVALIGN_FUZZ_POINT_CSV)
  (void)parse_point_csv(bytes, "fuzz.csv");
#elif defined(MVALIGN_FUZZ_KEYPOINTS_CSV)
  (void)parse_keypoints_csv(bytes, "fuzz.csv");
#elif defined(MVALIGN_FUZZ_OPENPOSE)
  (void)parse_openpose_frame(bytes, "fuzz.json");
#elif defined(MVALIGN_FUZZ_JSON)
  (void)json::parse(bytes);
#elif defined(MVALIGN_FUZZ_TOML)
  (void)toml::parse(bytes);
  (void)parse_calibration_toml(bytes, "fuzz.toml");
#elif defined(MVALIGN_FUZZ_CALIBRATION)
  (void)parse_qualisys_qca(bytes, "fuzz.qca.txt");
  (void)parse_panoptic_calibration(bytes, "fuzz.json");
  (void)parse_opencv_calibration(bytes, "fuzz.yml");
#elif defined(MVALIGN_FUZZ_MCAP)
  if (Result<mcap::Reader> r = mcap::Reader::from_bytes(std::string(bytes), "fuzz.mcap"))
    for (int n = 0; n < 100000; ++n) {
      Result<std::optional<mcap::Message>> m = r->next();
      if (!m || !m->has_value()) break;
    }
#elif defined(MVALIGN_FUZZ_ENVELOPE)
  if (Result<Message> m = wire::decode(std::span(data, size))) (void)wire::encode(*m);
#elif defined(MVALIGN_FUZZ_SYNCBOX)
  // both ends of the box's protocol: the host's decoder, and the box's request handling
  SyncBoxDecoder decoder;
  (void)decoder.feed(std::span(data, size));
  static sb_box box;
  static const sb_hal hal{nullptr, [](void*, std::uint8_t, std::uint64_t, std::uint32_t) {}, [](void*, std::uint8_t) {}, [](void*, int) {}};
  static const sb_hello_reply id{0, 2, 2, 0, 1'000'000, 0x000100, 1};
  sb_box_init(&box, &hal, &id);
  sb_box_rx(&box, data, size, 1000);
  for (std::uint32_t i = 0; i < 40; ++i) sb_box_on_input_edge(&box, static_cast<std::uint8_t>(i % 3), 1, 2000 + 10'000ull * i);
  std::uint8_t out[4096];
  (void)sb_box_poll(&box, 1'000'000, out, sizeof out);
#else
#error "define one MVALIGN_FUZZ_<NAME>"
#endif
  return 0;
}
