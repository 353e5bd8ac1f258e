#include "log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace relief {

static std::mutex log_mutex;
static std::vector<std::string> warnings;
static std::atomic<bool> quiet{false};

void log_warning(const std::string& message) {
  std::lock_guard<std::mutex> lock(log_mutex);
  // The same words twice (a cage read once for the triangle budget, once to tessellate) say nothing new.
  for (const std::string& w : warnings)
    if (w == message) return;
  warnings.push_back(message);
  std::fprintf(stderr, "relief: warning: %s\n", message.c_str());
}

void log_note(const std::string& message) {
  if (quiet) return;
  std::lock_guard<std::mutex> lock(log_mutex);
  std::fprintf(stderr, "relief: %s\n", message.c_str());
}

void set_quiet(bool q) { quiet = q; }
bool is_quiet() { return quiet; }

std::vector<std::string> recorded_warnings() {
  std::lock_guard<std::mutex> lock(log_mutex);
  return warnings;
}

void clear_recorded_warnings() {
  std::lock_guard<std::mutex> lock(log_mutex);
  warnings.clear();
}

}  // namespace relief
