// mvalignd: the live daemon (see app/daemon/daemon.hpp).
#include <atomic>
#include <csignal>
#include <optional>
#include <cstdio>
#include <string>
#include <vector>

#include "app/daemon/daemon.hpp"
#include "app/stop_signals.hpp"
#include "app/daemon/daemon_config.hpp"
#include "io/transport/curve_keys.hpp"

namespace {

void usage(std::FILE* out) {
  std::fputs(
      "usage: mvalignd [--config FILE] [--set section.key=value]... [--check-config] [--print-config] [--curve-keypair [FILE]]\n"
      "  --config FILE     TOML configuration (mvalignd --print-config shows every key and its default)\n"
      "  --set K=V         override one key, e.g. --set alignment.lag_frames=15 (repeatable)\n"
      "  --check-config    validate the configuration and exit (0: valid)\n"
      "  --print-config    print the configuration in effect as TOML and exit\n"
      "  --curve-keypair [FILE]  a new CURVE key pair: printed, or written to FILE (mode 0600, for\n"
      "                    security.curve_key_file) with its public key printed; then exit\n"
      "SIGTERM or SIGINT: commit what is pending, close the recording, exit 0.\n",
      out);
}

}  // namespace

int main(int argc, char** argv) {
  using namespace mvalign;
  std::string config_path;
  std::vector<std::string> overrides;
  bool check_only = false, print = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if ((a == "--config" || a == "--set") && i + 1 < argc) {
      (a == "--config" ? config_path : overrides.emplace_back()) = argv[++i];
    } else if (a == "--check-config") {
      check_only = true;
    } else if (a == "--print-config") {
      print = true;
    } else if (a == "--curve-keypair") {
      const std::optional<transport::CurveKeyPair> keys = transport::new_key_pair();
      if (!keys) {
        std::fprintf(stderr, "mvalignd: this libzmq has no CURVE support\n");
        return 1;
      }
      if (i + 1 < argc && argv[i + 1][0] != '-') {  // into a key file (mode 0600), the public key printed
        const std::string path = argv[i + 1];
        if (Status st = transport::write_key_file(path, *keys); !st) {
          std::fprintf(stderr, "mvalignd: %s\n", st.message().c_str());
          return 1;
        }
        std::printf("public %s\n", keys->public_z85.c_str());
        return 0;
      }
      std::printf("public %s\nsecret %s\n", keys->public_z85.c_str(), keys->secret_z85.c_str());
      return 0;
    } else if (a == "--help" || a == "-h") {
      usage(stdout);
      return 0;
    } else {
      std::fprintf(stderr, "mvalignd: unknown argument '%s'\n", a.c_str());
      usage(stderr);
      return 2;
    }
  }
  Result<daemon::DaemonConfig> config = daemon::read_config(config_path, overrides);
  if (!config) {
    std::fprintf(stderr, "mvalignd: %s\n", config.status().message().c_str());
    return 2;
  }
  if (print) {
    std::fputs(daemon::describe_config(*config).c_str(), stdout);
    return 0;
  }
  Result<std::unique_ptr<daemon::Daemon>> d = daemon::Daemon::create(*config);
  if (!d) {
    std::fprintf(stderr, "mvalignd: %s\n", d.status().message().c_str());
    return 2;
  }
  if (check_only) {
    std::printf("mvalignd: configuration is valid\n");
    return 0;
  }
  const std::atomic<bool>& stop = stop_on_signals();
  std::fprintf(stderr, "mvalignd: subscribing to %zu input(s); results on %s, status on %s, control on %s\n",
               config->input_endpoints.size(), config->results_endpoint.c_str(), config->status_endpoint.c_str(),
               config->control_endpoint.c_str());
  Status st = (*d)->run(stop);
  if (!st) {
    std::fprintf(stderr, "mvalignd: %s\n", st.message().c_str());
    return 1;
  }
  return 0;
}
