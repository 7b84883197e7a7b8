// The one settings table: typed keys bound to option fields, TOML in and out, the algorithms'
// options and mvalignd's configuration on it.
#include <gtest/gtest.h>

#include <set>

#include "align/options_table.hpp"
#include "app/daemon/daemon_config.hpp"
#include "core/settings.hpp"
#include "formats/settings_file.hpp"

namespace mvalign {
namespace {

struct Fields {
  double rate_hz = 30;
  int frames = 5;
  std::uint32_t seed = 1;
  bool on = true;
  std::string name = "a";
  std::vector<std::string> endpoints{"tcp://x:1"};
  std::vector<double> distances{1, 2};
};

SettingsTable table_of(Fields* f) {
  SettingsTable t;
  t.add("video.rate_hz", &f->rate_hz, "frame rate", "Hz");
  t.add("video.frames", &f->frames, "frames");
  t.add("video.seed", &f->seed, "seed");
  t.add("flags.on", &f->on, "switch");
  t.add("names.name", &f->name, "a name");
  t.add("names.endpoints", &f->endpoints, "endpoints");
  t.add("deep.er.distances", &f->distances, "distances", "m");
  return t;
}

TEST(Settings, TomlAndOverridesSetTheBoundFields) {
  Fields f;
  const SettingsTable t = table_of(&f);
  ASSERT_TRUE(apply_settings_toml(t, "[video]\nrate_hz = 59.94\nframes = 7\n[names]\nendpoints = [\"a\", \"b\"]\n[deep.er]\ndistances = [3.5]\n", "f.toml"));
  EXPECT_DOUBLE_EQ(f.rate_hz, 59.94);
  EXPECT_EQ(f.frames, 7);
  EXPECT_EQ(f.endpoints, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(f.distances, std::vector<double>{3.5});
  ASSERT_TRUE(apply_setting_override(t, "names.name=plain words"));
  EXPECT_EQ(f.name, "plain words") << "a bare word is a string";
  ASSERT_TRUE(apply_setting_override(t, "names.name=false"));
  EXPECT_EQ(f.name, "false") << "a string setting takes the text as it is";
  ASSERT_TRUE(apply_setting_override(t, "names.name=filesrc location=a.mp4 ! decodebin"));
  EXPECT_EQ(f.name, "filesrc location=a.mp4 ! decodebin");
  ASSERT_TRUE(apply_setting_override(t, "names.name=\"quoted\""));
  EXPECT_EQ(f.name, "quoted");
  ASSERT_TRUE(apply_setting_override(t, "flags.on=false"));
  EXPECT_FALSE(f.on);
  ASSERT_TRUE(apply_setting_override(t, "video.seed=4000000000"));
  EXPECT_EQ(f.seed, 4000000000u);
}

TEST(Settings, ErrorsNameWhereAndTheKey) {
  Fields f;
  const SettingsTable t = table_of(&f);
  const Status wrong_type = apply_settings_toml(t, "[video]\nframes = \"soon\"\n", "f.toml");
  EXPECT_EQ(wrong_type.message(), "f.toml: video.frames must be an integer");
  EXPECT_EQ(apply_settings_toml(t, "[video]\nframes = 2.5\n", "f.toml").message(), "f.toml: video.frames must be an integer");
  EXPECT_EQ(apply_setting_override(t, "video.seed=-1").message(), "--set: video.seed must be a whole number >= 0");
  EXPECT_EQ(apply_setting_override(t, "video.fps=30").message(), "--set: unknown key 'video.fps' (--print-config lists them)");
  EXPECT_FALSE(apply_setting_override(t, "=3"));
  EXPECT_FALSE(apply_settings_toml(t, "[video\n", "f.toml"));
  EXPECT_EQ(apply_settings_toml(t, "[names]\nendpoints = [1]\n", "f.toml").message(), "f.toml: names.endpoints must be an array of strings");
  EXPECT_EQ(f.frames, 5) << "a refused value leaves the field as it was";
}

TEST(Settings, DescribeIsTomlThatReadsBackToTheSameValues) {
  Fields f;
  f.name = "with \"quotes\", \\, a tab\tand a newline\n";
  f.rate_hz = 0.1;
  const SettingsTable t = table_of(&f);
  const std::string text = t.describe("test");
  EXPECT_NE(text.find("# frame rate [Hz]\nrate_hz = 0.1\n"), std::string::npos) << text;
  EXPECT_NE(text.find("[deep.er]\n"), std::string::npos);
  Fields g;
  g.rate_hz = 1;
  g.name.clear();
  g.on = false;
  ASSERT_TRUE(apply_settings_toml(table_of(&g), text, "described"));
  EXPECT_EQ(g.name, f.name);
  EXPECT_DOUBLE_EQ(g.rate_hz, f.rate_hz);
  EXPECT_TRUE(g.on);
}

TEST(Settings, EveryAlgorithmOptionHasOneDocumentedKey) {
  OnlineAlignOptions o;
  SettingsTable t;
  bind_online_options(&t, &o);
  std::set<std::string> names;
  for (const SettingsTable::Setting& s : t.settings()) {
    EXPECT_TRUE(names.insert(s.name).second) << "twice: " << s.name;
    EXPECT_FALSE(s.help.empty()) << s.name;
  }
  EXPECT_GT(names.size(), 90u);
  // A key reaches the options' field, and the options' own check refuses a bad value.
  o.intrinsics.width_px = 1920;
  o.intrinsics.height_px = 1080;
  ASSERT_TRUE(apply_setting_override(t, "offline.clean.gate_chi2=12.5"));
  EXPECT_DOUBLE_EQ(o.acquire.clean.gate_chi2, 12.5);
  ASSERT_TRUE(apply_setting_override(t, "alignment.lock.unlock_s=0.5"));
  EXPECT_DOUBLE_EQ(o.lock.unlock_s, 0.5);
  ASSERT_TRUE(apply_setting_override(t, "offline.camera_starts.distances_m=[3, 5]"));
  EXPECT_EQ(o.acquire.camera_starts.distances_m, (std::vector<double>{3, 5}));
  EXPECT_TRUE(o.check());
  ASSERT_TRUE(apply_setting_override(t, "offline.mcmc.clamp_px=0"));
  EXPECT_NE(o.check().message().find("offline.mcmc: clamp_px must be > 0"), std::string::npos) << o.check().message();
}

TEST(Settings, TheDaemonPrintsItsConfigurationWithNoArgumentsAsValidToml) {
  Result<daemon::DaemonConfig> c = daemon::read_config("", {});
  ASSERT_TRUE(c) << c.status().message();
  const std::string text = daemon::describe_config(*c);
  std::set<std::string> sections;
  std::size_t at = 0;
  while ((at = text.find("\n[", at)) != std::string::npos) {
    const std::size_t end = text.find(']', at);
    EXPECT_TRUE(sections.insert(text.substr(at + 2, end - at - 2)).second) << "a section twice: " << text.substr(at + 2, end - at - 2);
    at = end;
  }
  EXPECT_TRUE(sections.count("alignment") && sections.count("offline.mcmc") && sections.count("sync"));
  // Read back, then changed: the printed file is a configuration.
  daemon::DaemonConfig d;
  d.alignment.lag_frames = 1;
  ASSERT_TRUE(apply_settings_toml(daemon::settings_of(&d), text, "printed"));
  EXPECT_EQ(d.alignment.lag_frames, 60);
  EXPECT_TRUE(d.alignment.external_steps) << "not a key: the daemon runs its steps on workers";
  Result<daemon::DaemonConfig> bad = daemon::read_config("", {"outputs.results=nowhere"});
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.status().message().find("outputs.results"), std::string::npos);
}

}  // namespace
}  // namespace mvalign
