#include "flexmap/core/stop_signal.h"

#include <unistd.h>

#include <csignal>
#include <cstring>

namespace flexmap {
namespace {

volatile std::sig_atomic_t g_signal = 0;

void on_stop_signal(int signal) {
  if (g_signal != 0) {  // the second: stop now
    std::signal(signal, SIG_DFL);
    std::raise(signal);
    return;
  }
  g_signal = signal;
  static const char kMessage[] =
      "\nstop requested: finishing the current step and writing a checkpoint "
      "(send the signal again to stop at once)\n";
  const ssize_t n = ::write(STDERR_FILENO, kMessage, sizeof(kMessage) - 1);
  (void)n;
}

}  // namespace

void install_stop_handlers() {
  struct sigaction action;
  std::memset(&action, 0, sizeof(action));
  action.sa_handler = on_stop_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_RESTART;  // blocking calls resume; the flag is polled
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

int stop_requested() { return g_signal; }

const char* stop_signal_name(int signal) {
  switch (signal) {
    case SIGINT:
      return "SIGINT";
    case SIGTERM:
      return "SIGTERM";
    default:
      return "a signal";
  }
}

}  // namespace flexmap
