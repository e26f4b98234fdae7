#include "appearance/model_terms.h"

#include <gtest/gtest.h>

#include <limits>

namespace lumitree {
namespace {

ReconstructionTerms Declared() {
  ReconstructionTerms t;
  t.declared = true;
  t.shadow_rays = false;
  t.environment = false;
  t.clip_level = 1.0;
  t.notes = {"shadows not declared: no shadow rays traced", "unknown effect µ-warp ignored", ""};
  return t;
}

Result<ReconstructionTerms> RoundTrip(const ReconstructionTerms& t) {
  ByteWriter w;
  t.Serialize(w);
  EXPECT_EQ(w.bytes().size(), t.PayloadBytes());
  ByteReader r(w.bytes());
  auto back = ReconstructionTerms::Deserialize(r);
  EXPECT_EQ(r.remaining(), 0u);
  return back;
}

TEST(ModelTerms, RoundTripKeepsEveryFieldAndNote) {
  for (const ReconstructionTerms& t : {ReconstructionTerms(), Declared()}) {
    const auto back = RoundTrip(t);
    ASSERT_TRUE(back.ok()) << back.message();
    EXPECT_EQ(back->declared, t.declared);
    EXPECT_EQ(back->shadow_rays, t.shadow_rays);
    EXPECT_EQ(back->environment, t.environment);
    EXPECT_EQ(back->clip_level, t.clip_level);
    EXPECT_EQ(back->notes, t.notes);
    EXPECT_EQ(back->ToJson(), t.ToJson());
  }
  EXPECT_EQ(Declared().ToJson()["clip_level"], 1.0);
  EXPECT_TRUE(ReconstructionTerms().ToJson()["clip_level"].is_null());
}

// The bytes of a record, with each field settable, so that a test can write what the writer
// never would.
std::string Record(uint32_t flags, double clip, const std::vector<std::string>& notes,
                   uint32_t count_override = 0) {
  ByteWriter w;
  w.Put<uint32_t>(flags);
  w.Put<double>(clip);
  w.Put<uint32_t>(count_override ? count_override : static_cast<uint32_t>(notes.size()));
  for (const std::string& n : notes) {
    w.Put<uint32_t>(static_cast<uint32_t>(n.size()));
    w.PutBytes(n.data(), n.size());
  }
  return w.bytes();
}

std::string Refusal(const std::string& bytes) {
  ByteReader r(bytes);
  const auto t = ReconstructionTerms::Deserialize(r);
  return t.ok() ? "accepted" : t.message();
}

TEST(ModelTerms, HostileRecordsAreRefusedNamingTheField) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(Refusal(Record(3, 0.0, {"fine"})), "accepted");
  EXPECT_EQ(Refusal(Record(8, 0.0, {})), "accepted");  // the environment term
  EXPECT_NE(Refusal(Record(16, 0.0, {})).find("terms: unknown flags 16"), std::string::npos);
  EXPECT_NE(Refusal(Record(4, nan, {})).find("terms: clip_level"), std::string::npos);
  EXPECT_NE(Refusal(Record(4, -1.0, {})).find("terms: clip_level"), std::string::npos);
  // A clip level without its flag is ignored, as the writer stores 0 there.
  EXPECT_EQ(Refusal(Record(0, nan, {})), "accepted");
  EXPECT_NE(Refusal(Record(0, 0.0, {}, ReconstructionTerms::kMaxNotes + 1)).find("at most 64"),
            std::string::npos);
  EXPECT_NE(Refusal(Record(0, 0.0, {"a\nb"})).find("terms: notes[0]"), std::string::npos);
  EXPECT_NE(Refusal(Record(0, 0.0, {"ok", "\xff\xfe"})).find("terms: notes[1]: not UTF-8"),
            std::string::npos);
  EXPECT_NE(Refusal(Record(0, 0.0, {std::string(ReconstructionTerms::kMaxNoteBytes + 1, 'x')}))
                .find("over 4096 bytes"),
            std::string::npos);
  // Truncated anywhere: in the fixed fields, a note's length or its bytes.
  const std::string whole = Record(7, 1.0, {"shadows not declared"});
  for (size_t cut = 0; cut < whole.size(); ++cut)
    EXPECT_NE(Refusal(whole.substr(0, cut)), "accepted") << cut;
}

}  // namespace
}  // namespace lumitree
