/* syncbox-softbox: the firmware core on a simulated board (soft_board.h) behind a TCP port, so
 * mvalign-syncbox and the daemon can be run without the box: `syncbox-softbox --port 5630
 * --sync-hz 100 --ppm 40`, then `mvalign-syncbox --device tcp:127.0.0.1:5630`. One host at a
 * time; a host that leaves is waited for again (the box is "replugged"). */
#define _POSIX_C_SOURCE 200809L
#include <netinet/in.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "soft_board.h"

static volatile sig_atomic_t stopping = 0;
static void on_signal(int s) { (void)s; stopping = 1; }

int main(int argc, char** argv) {
  int port = 5630;
  double seconds = 0;
  soft_board_options o = {100.0, 0.0, 0x50F7B0C5u, 0};
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--port") && i + 1 < argc) port = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--sync-hz") && i + 1 < argc) o.sync_hz = atof(argv[++i]);
    else if (!strcmp(argv[i], "--ppm") && i + 1 < argc) o.sync_ppm = atof(argv[++i]);
    else if (!strcmp(argv[i], "--seconds") && i + 1 < argc) seconds = atof(argv[++i]);
    else {
      fprintf(stderr, "usage: syncbox-softbox [--port N] [--sync-hz HZ] [--ppm PPM] [--seconds S]\n");
      return 2;
    }
  }
  signal(SIGINT, on_signal);
  signal(SIGTERM, on_signal);
  signal(SIGPIPE, SIG_IGN);
  const int listener = socket(AF_INET, SOCK_STREAM, 0);
  const int yes = 1;
  setsockopt(listener, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  struct sockaddr_in addr;
  memset(&addr, 0, sizeof addr);
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = htons((uint16_t)port);
  if (bind(listener, (struct sockaddr*)&addr, sizeof addr) != 0 || listen(listener, 1) != 0) {
    perror("syncbox-softbox: 127.0.0.1");
    return 1;
  }
  fprintf(stderr, "syncbox-softbox: listening on 127.0.0.1:%d (sync %.1f Hz, %+.1f ppm)\n", port, o.sync_hz, o.sync_ppm);
  o.origin_ns = soft_board_monotonic_ns();
  const int64_t end = seconds > 0 ? o.origin_ns + (int64_t)(seconds * 1e9) : INT64_MAX;
  while (!stopping && soft_board_monotonic_ns() < end) {
    const int fd = accept(listener, NULL, NULL);
    if (fd < 0) continue;
    static soft_board board;  /* a new host: the box as after a power cycle, its clock running on */
    soft_board_init(&board, &o);
    const struct timespec tick = {0, 200000};
    while (!stopping && soft_board_monotonic_ns() < end && soft_board_step(&board, fd) == 0) nanosleep(&tick, NULL);
    close(fd);
    fprintf(stderr, "syncbox-softbox: host left\n");
  }
  close(listener);
  return 0;
}
