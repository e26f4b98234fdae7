#include "util/atomic_file.h"

#include <limits.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>

#include "util/checksum.h"

namespace lumitree {
namespace {

std::atomic<unsigned> g_counter{0};

// Live temporary files, readable from a signal handler: a slot's path is written while its
// state is kFilling and read only while it is kLive. With every slot taken, a temporary file is
// simply not registered; a signal then leaves it for the next run's stale cleanup.
constexpr int kSlots = 64;
enum SlotState : int { kFree = 0, kFilling = 1, kLive = 2 };
struct LiveSlot {
  std::atomic<int> state{kFree};
  char path[PATH_MAX];
};
LiveSlot g_live[kSlots];

int Register(const std::filesystem::path& temp) {
  const std::string& p = temp.native();
  if (p.size() >= PATH_MAX) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (g_live[i].state.compare_exchange_strong(expected, kFilling)) {
      std::memcpy(g_live[i].path, p.c_str(), p.size() + 1);
      g_live[i].state.store(kLive);
      return i;
    }
  }
  return -1;
}

void Unregister(int slot) {
  if (slot >= 0) g_live[slot].state.store(kFree);
}

extern "C" void RemoveLiveAndExit(int sig) {
  // Only async-signal-safe calls here: unlink and _exit.
  for (LiveSlot& s : g_live) {
    if (s.state.load() == kLive) ::unlink(s.path);
  }
  ::_exit(128 + sig);
}

// Eight hex digits naming this machine, so that stale cleanup on a shared folder never removes
// another machine's live temporary file that happens to carry a PID that is free here.
const std::string& HostTag() {
  static const std::string tag = [] {
    char host[256] = {};
    ::gethostname(host, sizeof(host) - 1);
    char hex[9];
    std::snprintf(hex, sizeof(hex), "%08x", unsigned(Fnv1a64(host) & 0xffffffffu));
    return std::string(hex);
  }();
  return tag;
}

// Shortens `s` to at most `bytes` bytes without splitting a UTF-8 sequence.
std::string Truncated(const std::string& s, size_t bytes) {
  if (s.size() <= bytes) return s;
  size_t cut = bytes;
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
  return s.substr(0, cut);
}

// Removes the stale temporaries of `folder` once per process and folder.
void RemoveStaleTemporaries(const std::filesystem::path& folder) {
  static std::mutex mutex;
  static std::set<std::filesystem::path> done;
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (!done.insert(folder).second) return;
  }
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(
           folder.empty() ? std::filesystem::path(".") : folder, ec)) {
    const std::string name = entry.path().filename().string();
    if (IsStaleTemporary(name)) std::filesystem::remove(entry.path(), ec);
  }
}

}  // namespace

std::string TemporaryNameFor(const std::filesystem::path& target, unsigned serial) {
  // Keep the extension last: some writers (OpenImageIO) pick the format from it.
  const std::string suffix = ".tmp-" + HostTag() + "-" + std::to_string(::getpid()) + "-" +
                             std::to_string(serial) + target.extension().string();
  constexpr size_t kNameMax = NAME_MAX;
  const size_t room = kNameMax > suffix.size() + 1 ? kNameMax - suffix.size() - 1 : 0;
  std::string name = ".";  // appended, not "." + ...: GCC 12 warns falsely (-Wrestrict) there
  name += Truncated(target.stem().string(), room);
  name += suffix;
  return name;
}

bool IsStaleTemporary(const std::string& name) {
  if (name.empty() || name[0] != '.') return false;
  const std::string marker = ".tmp-" + HostTag() + "-";
  const size_t at = name.rfind(marker);
  if (at == std::string::npos) return false;
  size_t i = at + marker.size(), digits = 0;
  long long pid = 0;
  while (i < name.size() && name[i] >= '0' && name[i] <= '9' && digits < 10) {
    pid = pid * 10 + (name[i++] - '0');
    ++digits;
  }
  if (digits == 0 || i >= name.size() || name[i] != '-' || pid <= 0 || pid > INT_MAX) return false;
  if (pid == ::getpid()) return false;
  return ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH;
}

AtomicFile::AtomicFile(std::filesystem::path target) : target_(std::move(target)) {
  RemoveStaleTemporaries(target_.parent_path());
  temp_ = target_.parent_path() / TemporaryNameFor(target_, g_counter++);
  slot_ = Register(temp_);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove(temp_, ec);
  }
  Unregister(slot_);
}

Status AtomicFile::Commit() {
  std::error_code ec;
  std::filesystem::rename(temp_, target_, ec);
  if (ec) return Status::Error(target_.string() + ": cannot write: " + ec.message());
  committed_ = true;
  Unregister(slot_);
  slot_ = -1;
  return Status::Ok();
}

Status WriteBytes(const AtomicFile& file, const std::string& bytes) {
  const std::string name = file.target().string();
  std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
  if (!out) return Status::Error(name + ": cannot write: " + std::strerror(errno));
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) return Status::Error(name + ": write failed: " + std::strerror(errno));
  return Status::Ok();
}

Status WriteFileAtomically(const std::filesystem::path& target, const std::string& bytes) {
  AtomicFile file(target);
  if (Status s = WriteBytes(file, bytes); !s.ok()) return s;
  return file.Commit();
}

void InstallSignalCleanup() {
  struct sigaction action = {};
  action.sa_handler = RemoveLiveAndExit;
  // The three block each other, so that a second signal cannot cut the cleanup short.
  sigemptyset(&action.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&action.sa_mask, sig);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) ::sigaction(sig, &action, nullptr);
}

}  // namespace lumitree
