// Progress of long steps on stderr, one line per update when stderr is not a terminal, a
// rewritten line when it is. Silent when disabled (--quiet).
#pragma once

#include <cstddef>
#include <mutex>
#include <string>

namespace lumitree {

class Progress {
 public:
  Progress(std::string label, size_t total, bool enabled);
  ~Progress();
  // Thread-safe. Prints at most ~20 updates over the whole step.
  void Advance(size_t count = 1);
  void Done();

  static void SetEnabled(bool enabled);
  static bool Enabled();

 private:
  std::string label_;
  size_t total_;
  size_t done_ = 0;
  size_t last_printed_ = 0;
  bool enabled_;
  bool tty_;
  bool finished_ = false;
  std::mutex mutex_;
};

}  // namespace lumitree
