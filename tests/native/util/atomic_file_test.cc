#include "util/atomic_file.h"

#include <gtest/gtest.h>
#include <limits.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>

namespace lumitree {
namespace {

std::filesystem::path FreshFolder(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() /
             ("lumitree_util_test_" + std::to_string(::getpid()) + "_" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

size_t Entries(const std::filesystem::path& dir) {
  size_t n = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFile, CommitRenamesAndDestructionRemoves) {
  const auto dir = FreshFolder("commit");
  {
    AtomicFile kept(dir / "kept.bin");
    ASSERT_TRUE(WriteBytes(kept, "abc").ok());
    ASSERT_TRUE(kept.Commit().ok());
    AtomicFile dropped(dir / "dropped.bin");
    ASSERT_TRUE(WriteBytes(dropped, "abc").ok());
    EXPECT_TRUE(std::filesystem::exists(dropped.temp_path()));
  }
  EXPECT_EQ(Entries(dir), 1u);
  EXPECT_TRUE(std::filesystem::exists(dir / "kept.bin"));
  std::filesystem::remove_all(dir);
}

TEST(AtomicFile, TemporaryNamesFitNameMaxAndKeepTheExtension) {
  const std::string stem(NAME_MAX - 4, 'a');  // the longest name with ".exr" a folder allows
  const std::string name = TemporaryNameFor("/x/" + stem + ".exr", 123456789u);
  EXPECT_LE(name.size(), size_t{NAME_MAX});
  EXPECT_TRUE(name.ends_with(".exr")) << name;
  // A multi-byte character at the cut is dropped whole, not split.
  const std::string wide = std::string(NAME_MAX - 10, 'b') + "\xc3\xa9\xc3\xa9\xc3\xa9\xc3\xa9";
  const std::string cut = TemporaryNameFor("/x/" + wide + ".exr", 7u);
  EXPECT_LE(cut.size(), size_t{NAME_MAX});
  const size_t tmp = cut.find(".tmp-");
  ASSERT_NE(tmp, std::string::npos);
  EXPECT_NE(static_cast<unsigned char>(cut[tmp - 1]), 0xc3u) << "split a UTF-8 sequence";
  // And a long name can be written and committed.
  const auto dir = FreshFolder("long");
  ASSERT_TRUE(WriteFileAtomically(dir / (stem + ".exr"), "x").ok());
  EXPECT_TRUE(std::filesystem::exists(dir / (stem + ".exr")));
  std::filesystem::remove_all(dir);
}

TEST(AtomicFile, StaleTemporariesOfEndedProcessesAreRecognisedAndRemoved) {
  const auto dir = FreshFolder("stale");
  // A child writes a temporary file and ends without removing it, as SIGKILL would leave it.
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::ofstream(dir / TemporaryNameFor(dir / "model.lumitree", 0)) << "half";
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_EQ(Entries(dir), 1u);
  const std::string left = std::filesystem::directory_iterator(dir)->path().filename().string();
  EXPECT_TRUE(IsStaleTemporary(left)) << left;
  // This process's own temporaries, a live process's and other names are never stale.
  EXPECT_FALSE(IsStaleTemporary(TemporaryNameFor(dir / "model.lumitree", 0)));
  std::string parents = left;
  const std::string own = std::to_string(child) + "-";
  parents.replace(parents.rfind(own), own.size(), std::to_string(::getppid()) + "-");
  EXPECT_FALSE(IsStaleTemporary(parents)) << parents;
  std::string other_host = left;
  const size_t tag = other_host.find(".tmp-") + 5;
  other_host[tag] = other_host[tag] == '0' ? '1' : '0';
  EXPECT_FALSE(IsStaleTemporary(other_host)) << other_host;
  EXPECT_FALSE(IsStaleTemporary("model.lumitree"));
  EXPECT_FALSE(IsStaleTemporary(".model.tmp-zz-1-0.lumitree"));
  // The next writer into the folder removes the stale file.
  ASSERT_TRUE(WriteFileAtomically(dir / "other.bin", "x").ok());
  EXPECT_EQ(Entries(dir), 1u);
  EXPECT_TRUE(std::filesystem::exists(dir / "other.bin"));
  std::filesystem::remove_all(dir);
}

TEST(AtomicFile, TerminationSignalsRemoveLiveTemporariesAndExitWith128PlusSignal) {
  for (int sig : {SIGTERM, SIGINT, SIGHUP}) {
    const auto dir = FreshFolder("signal" + std::to_string(sig));
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      InstallSignalCleanup();
      AtomicFile a(dir / "a.bin"), b(dir / "b.exr");
      const bool ok = WriteBytes(a, "a").ok() && WriteBytes(b, "b").ok();
      if (!ok) ::_exit(2);
      ::raise(sig);
      ::_exit(3);  // not reached: the handler exits
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFEXITED(status)) << "signal " << sig;
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig);
    EXPECT_EQ(Entries(dir), 0u) << "signal " << sig << " left a temporary file";
    std::filesystem::remove_all(dir);
  }
}

}  // namespace
}  // namespace lumitree
