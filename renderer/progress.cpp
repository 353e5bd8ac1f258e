#include "progress.h"

#include <unistd.h>

#include <cstdio>

namespace relief {

std::string format_duration(double seconds) {
  char text[64];
  if (seconds < 60) std::snprintf(text, sizeof text, "%.1fs", seconds);
  else if (seconds < 3600) std::snprintf(text, sizeof text, "%dm%02ds", int(seconds) / 60, int(seconds) % 60);
  else std::snprintf(text, sizeof text, "%dh%02dm", int(seconds) / 3600, (int(seconds) / 60) % 60);
  return text;
}

progress_bar::progress_bar(std::string label, long total, bool quiet)
    : label_(std::move(label)), total_(total > 0 ? total : 1), quiet_(quiet), tty_(isatty(2)),
      start_(std::chrono::steady_clock::now()) {}

void progress_bar::advance(long amount) {
  if (quiet_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  done_ += amount;
  print_locked(done_);
}

void progress_bar::print_locked(long done) {
  int percent = int(100 * done / total_);
  double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  double eta = done > 0 ? elapsed * double(total_ - done) / double(done) : 0;
  if (tty_) {
    if (percent == last_reported_ && done < total_) return;
    last_reported_ = percent;
    const int width = 30;
    int filled = width * percent / 100;
    std::string bar(filled, '#');
    bar.append(width - filled, '-');
    std::fprintf(stderr, "\r%s [%s] %3d%%  elapsed %s  ETA %s   ", label_.c_str(), bar.c_str(), percent,
                 format_duration(elapsed).c_str(), format_duration(eta).c_str());
  } else {
    int quarter = percent / 25;
    if (quarter == last_reported_) return;
    last_reported_ = quarter;
    std::fprintf(stderr, "%s: %d%% (elapsed %s, ETA %s)\n", label_.c_str(), quarter * 25,
                 format_duration(elapsed).c_str(), format_duration(eta).c_str());
  }
  std::fflush(stderr);
}

void progress_bar::finish() {
  if (quiet_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  if (finished_) return;
  finished_ = true;
  // Work stopped early (Ctrl-C) shows how far it got: the bar claimed 100% for a partial render.
  if (done_ < total_) {
    if (tty_) {
      last_reported_ = -1;  // redrawn even at a percentage already shown
      print_locked(done_);
    } else {
      const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
      std::fprintf(stderr, "%s: stopped at %d%% (elapsed %s)\n", label_.c_str(), int(100 * done_ / total_),
                   format_duration(elapsed).c_str());
    }
  }
  if (tty_) std::fprintf(stderr, done_ < total_ ? " stopped\n" : "\n");
}

}  // namespace relief
