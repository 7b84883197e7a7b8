#include "sim/app/replay_command.hpp"

#include <atomic>
#include <csignal>
#include <cstdio>

#include "formats/file_bytes.hpp"
#include "sim/app/synth_command.hpp"
#include "sim/replay/replayer.hpp"
#include "sim/session/session_files.hpp"

namespace mvalign::sim {
namespace {

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop = true; }

void usage(const std::string& error, std::FILE* out = stderr) {
  std::fprintf(out,
               "%s%susage: mvalign-sim replay [SESSION.mcap] [options]\n"
               "  SESSION.mcap            a recording; without one, a session is synthesised (options below)\n"
               "  --endpoint E            where to publish (default tcp://127.0.0.1:5601)\n"
               "  --speed N|max           times real time (default 1); max: as fast as the receiver takes it\n"
               "  --fault SPEC            inject a fault (repeatable):\n%s"
               "  --topics T1,T2          only these topics (/mocap, /keypoints, /video, /sync, /truth)\n"
               "  --wait-s S              wait this long for a subscriber (default 10)\n"
               "  --report FILE           write what was sent and injected as JSON\n"
               "session options:\n%s",
               error.c_str(), error.empty() ? "" : "\n\n", fault_help().c_str(), kSessionOptionsHelp);
}

}  // namespace

int run_replay(const std::vector<std::string>& argv) {
  std::vector<std::string> names = kSessionOptionNames;
  for (const char* n : {"endpoint", "speed", "fault", "topics", "wait-s", "report"}) names.push_back(n);
  Args a = parse_args(argv, names);
  if (a.has("help")) return usage("", stdout), 0;
  const SessionOptions so = session_options_from(&a);
  ReplayOptions ro;
  if (const std::string* e = a.get("endpoint")) ro.endpoint = *e;
  if (const std::string* s = a.get("speed")) {
    if (*s == "max") ro.speed = 0;
    else if (auto v = a.number("speed", 1e-3, 1e6)) ro.speed = *v;
  }
  if (auto v = a.number("wait-s", 0, 3600)) ro.wait_subscriber_s = *v;
  if (auto v = a.integer("seed", 0, 0xffffffffLL)) ro.seed = static_cast<std::uint32_t>(*v);
  if (a.options.count("fault"))
    for (const std::string& spec : a.options["fault"]) {
      Result<Fault> f = parse_fault(spec);
      if (!f) { a.error = f.status().message(); break; }
      ro.faults.push_back(*f);
    }
  if (const std::string* t = a.get("topics")) {
    std::size_t begin = 0;
    while (begin <= t->size()) {
      const std::size_t end = std::min(t->find(',', begin), t->size());
      if (end > begin) ro.topics.insert(t->substr(begin, end - begin));
      begin = end + 1;
    }
  }
  if (!a.error.empty() || a.positional.size() > 1) {
    usage(a.error);
    return 2;
  }
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  ro.stop = &g_stop;

  Result<ReplayReport> report = Status(ErrorCode::kInvalidArgument, "nothing replayed");
  if (a.positional.size() == 1) {
    Result<recording::Player> player = recording::Player::open(a.positional[0]);
    if (!player) {
      std::fprintf(stderr, "mvalign-sim: %s\n", player.status().message().c_str());
      return 1;
    }
    report = replay(recording_source(&*player), ro);
    if (report && player->truncated())
      std::fprintf(stderr, "mvalign-sim: %s is cut off at byte %llu: replayed every complete record before it\n",
                   a.positional[0].c_str(), static_cast<unsigned long long>(player->offset()));
  } else {
    Result<Session> s = synthesize_session(so);
    if (!s) {
      std::fprintf(stderr, "mvalign-sim: %s\n", s.status().message().c_str());
      return 1;
    }
    const std::vector<recording::RecordedMessage> messages = session_messages(*s);
    report = replay(vector_source(&messages), ro);
  }
  if (!report) {
    std::fprintf(stderr, "mvalign-sim: %s\n", report.status().message().c_str());
    return 1;
  }
  std::printf("%s\n", report->to_json().c_str());
  if (const std::string* path = a.get("report")) {
    Status st = write_file_atomic(*path, report->to_json() + "\n");
    if (!st) {
      std::fprintf(stderr, "mvalign-sim: %s\n", st.message().c_str());
      return 1;
    }
  }
  return g_stop ? 130 : 0;
}

}  // namespace mvalign::sim
