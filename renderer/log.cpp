#include "log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace relief {

static std::mutex log_mutex;
static std::vector<std::string> warnings;
static std::vector<std::string> repeat_keys;
static std::atomic<bool> quiet{false};

void log_warning(const std::string& message, const std::string& repeat_key) {
  std::lock_guard<std::mutex> lock(log_mutex);
  // The same words twice (a cage read once for the triangle budget, once to tessellate) say nothing new.
  for (const std::string& w : warnings)
    if (w == message) return;
  if (!repeat_key.empty()) {
    for (const std::string& k : repeat_keys)
      if (k == repeat_key) return;
    repeat_keys.push_back(repeat_key);
  }
  warnings.push_back(message);
  std::fprintf(stderr, "relief: warning: %s\n", printable_utf8(message).c_str());
}

void log_note(const std::string& message) {
  if (quiet) return;
  std::lock_guard<std::mutex> lock(log_mutex);
  std::fprintf(stderr, "relief: %s\n", printable_utf8(message).c_str());
}

std::string printable_utf8(const std::string& text, bool keep_newlines) {
  static const char* hex = "0123456789ABCDEF";
  std::string out;
  for (size_t i = 0; i < text.size();) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    size_t length = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    bool valid = length > 0 && i + length <= text.size() && (length > 1 || (c >= 0x20 && c != 0x7F) || (c == '\n' && keep_newlines));
    for (size_t k = 1; valid && k < length; ++k) valid = (static_cast<unsigned char>(text[i + k]) >> 6) == 0x2;
    if (valid) {
      out.append(text, i, length);
      i += length;
    } else {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
      ++i;
    }
  }
  return out;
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
  repeat_keys.clear();
}

}  // namespace relief
