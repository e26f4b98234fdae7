#include "util/progress.h"

#include <unistd.h>

#include <atomic>
#include <cstdio>

namespace lumitree {
namespace {
std::atomic<bool> g_enabled{true};
}

void Progress::SetEnabled(bool enabled) { g_enabled = enabled; }
bool Progress::Enabled() { return g_enabled; }

Progress::Progress(std::string label, size_t total, bool enabled)
    : label_(std::move(label)),
      total_(total),
      enabled_(enabled && g_enabled),
      tty_(::isatty(STDERR_FILENO) != 0) {}

Progress::~Progress() { Done(); }

void Progress::Advance(size_t count) {
  if (!enabled_) return;
  std::lock_guard<std::mutex> lock(mutex_);
  done_ += count;
  const size_t step = total_ / 20 + 1;
  if (done_ - last_printed_ >= step || done_ == total_) {
    last_printed_ = done_;
    std::fprintf(stderr, tty_ ? "\r%s %zu/%zu" : "%s %zu/%zu\n", label_.c_str(), done_, total_);
    std::fflush(stderr);
  }
}

void Progress::Done() {
  if (!enabled_ || finished_) return;
  finished_ = true;
  if (tty_) std::fprintf(stderr, "\n");
}

}  // namespace lumitree
