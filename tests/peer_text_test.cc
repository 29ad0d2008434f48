// Peer strings: the bounds Decode puts on them and the one way they are printed
// (proto/peer_text.h).
#include "proto/peer_text.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "proto/messages.h"

namespace vida::proto {
namespace {

TEST(PeerText, PrintableEscapesWhatATerminalWouldObey) {
  // C0 and DEL, the C1 CSI (U+009B, 0xc2 0x9b), a bidirectional override (U+202E), a line
  // separator (U+2028) and bytes that are not UTF-8.
  EXPECT_EQ(Printable("evil\x1b[2J\x07"), "evil\\x1b[2J\\x07");
  EXPECT_EQ(Printable("a\nb\r\t\x7f"), "a\\x0ab\\x0d\\x09\\x7f");
  EXPECT_EQ(Printable("x\xc2\x9b"
                      "31m"),
            "x\\xc2\\x9b31m");
  EXPECT_EQ(Printable("abc\xe2\x80\xae"
                      "gpj.exe"),
            "abc\\xe2\\x80\\xaegpj.exe");
  EXPECT_EQ(Printable("\xe2\x80\xa8"), "\\xe2\\x80\\xa8");
  EXPECT_EQ(Printable("\xff\xc3"), "\\xff\\xc3");           // invalid, cut short
  EXPECT_EQ(Printable("\xc0\xaf"), "\\xc0\\xaf");           // overlong '/'
  EXPECT_EQ(Printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");  // a surrogate
  EXPECT_EQ(Printable(std::string("nul\0!", 5)), "nul\\x00!");
}

TEST(PeerText, PrintableKeepsTextAsItIs) {
  for (const std::string s : {"rack-01:4242", "nodo-è", "東京-7", "a\\x1b is shown as it is", "",
                              "emoji \xf0\x9f\x98\x80"})
    EXPECT_EQ(Printable(s), s);
  // Idempotent: a line escaped twice (by the scheduler, then by the CLI) reads the same.
  for (const std::string s : {"evil\x1b[2J\x07", "x\xc2\x9b\xff", "\\x1b"})
    EXPECT_EQ(Printable(Printable(s)), Printable(s)) << s;
}

TEST(PeerText, TruncatedStaysWithinItsBoundAtACharacterBoundary) {
  EXPECT_EQ(Truncated("short", 32), "short");
  const std::string exact(1024, 'a');
  EXPECT_EQ(Truncated(exact, 1024), exact);
  const std::string big(4 << 20, 'x');
  const std::string cut = Truncated(big, kMaxTextBytes);
  EXPECT_LE(cut.size(), kMaxTextBytes);
  EXPECT_EQ(cut.substr(0, 100), std::string(100, 'x'));
  EXPECT_NE(cut.find("(4194304 bytes cut)"), std::string::npos) << cut.substr(cut.size() - 40);
  // Cut among two-byte characters: never half of one (the summary is JSON, which must be UTF-8).
  std::string accents;
  for (int i = 0; i < 600; ++i) accents += "\xc3\xa8";
  for (size_t max : {32u, 33u, 255u, 256u}) {
    const std::string t = Truncated(accents, max);
    EXPECT_LE(t.size(), max);
    EXPECT_NO_THROW(nlohmann::json(t).dump()) << max;
  }
}

Expected<Message> DecodeHello(const std::string& worker, const std::string& host = "h") {
  return Decode(
      {"vida/4 HELLO",
       nlohmann::json{{"worker", worker}, {"host", host}, {"pid", 1}, {"threads", 1}}.dump()});
}

TEST(PeerText, NamesAndIdsBeyondTheBoundAreProtocolViolations) {
  EXPECT_TRUE(DecodeHello(std::string(kMaxNameBytes, 'w')));
  for (const auto& hello : {DecodeHello(std::string(kMaxNameBytes + 1, 'w')),
                            DecodeHello("w", std::string(kMaxNameBytes + 1, 'h'))}) {
    ASSERT_FALSE(hello);
    EXPECT_EQ(hello.code(), ErrorCode::kMalformedMessage);
    EXPECT_NE(hello.error().find("is longer than 255 bytes (256)"), std::string::npos)
        << hello.error();
  }
  // A body of megabytes is refused before it is parsed, whatever it holds.
  const auto huge = DecodeHello(std::string(4 << 20, 'w'));
  ASSERT_FALSE(huge);
  EXPECT_NE(huge.error().find("HELLO: a body of 4194"), std::string::npos) << huge.error();
  EXPECT_NE(huge.error().find("(at most 4096)"), std::string::npos) << huge.error();
  const std::string long_id(kMaxNameBytes + 1, 'j');
  EXPECT_FALSE(
      Decode({"vida/4 FAILURE",
              nlohmann::json{{"job", long_id}, {"retryable", true}, {"message", "m"}, {"credit", 0}}
                  .dump()}));
  EXPECT_FALSE(Decode({"vida/4 RECORD_REQUEST", nlohmann::json{{"hash", long_id}}.dump()}));
  // In a batch: a bad result, with no job id kept; in lists of ids: skipped.
  Result r;
  r.job = long_id;
  auto results =
      Decode({"vida/4 RESULT", nlohmann::json{{"results", {ToJson(r)}}, {"credit", 0}}.dump()});
  ASSERT_TRUE(results);
  const auto& batch = std::get<Results>(*results);
  ASSERT_EQ(batch.bad.size(), 1u);
  EXPECT_EQ(batch.bad[0].job, "");
  EXPECT_NE(batch.bad[0].error.find("job id longer than 255 bytes"), std::string::npos);
  auto beat = Decode({"vida/4 HEARTBEAT", nlohmann::json{{"held", {"a", long_id, "b"}}}.dump()});
  ASSERT_TRUE(beat);
  EXPECT_EQ(*std::get<Heartbeat>(*beat).held, (std::vector<std::string>{"a", "b"}));
}

TEST(PeerText, LongTextsAreCutWithAMarker) {
  const std::string why(20000, 'e');
  auto f = Decode(
      {"vida/4 FAILURE",
       nlohmann::json{{"job", "j"}, {"retryable", false}, {"message", why}, {"credit", 0}}.dump()});
  ASSERT_TRUE(f);
  const std::string& message = std::get<Failure>(*f).message;
  EXPECT_LE(message.size(), kMaxTextBytes);
  EXPECT_NE(message.find("(20000 bytes cut)"), std::string::npos);
  auto bye = Decode({"vida/4 BYE", nlohmann::json{{"reason", why}}.dump()});
  ASSERT_TRUE(bye);
  EXPECT_LE(std::get<Bye>(*bye).text.size(), kMaxTextBytes);
  // Beyond the body's bound, the message is refused instead.
  EXPECT_FALSE(Decode({"vida/4 BYE", nlohmann::json{{"reason", std::string(70000, 'e')}}.dump()}));
}

}  // namespace
}  // namespace vida::proto
