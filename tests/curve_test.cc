#include "proto/curve.h"

#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

namespace vida::proto {
namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("vida-curve-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(p);
  return p;
}

TEST(Curve, KeyFilesRoundTripAndAreNeverOverwritten) {
  if (!CurveAvailable()) GTEST_SKIP() << "libzmq without CURVE";
  const fs::path dir = Scratch("keys");
  auto k = GenerateKeyPair();
  ASSERT_TRUE(k) << k.error();
  EXPECT_TRUE(ValidKey(k->public_key) && ValidKey(k->secret_key));
  auto path = WriteKeyPair(dir.string(), "rack1", *k);
  ASSERT_TRUE(path) << path.error();
  struct stat st {};
  ASSERT_EQ(::stat(path->c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);
  auto back = ReadKeyPair(*path);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->public_key, k->public_key);
  EXPECT_EQ(back->secret_key, k->secret_key);
  EXPECT_EQ(*ReadPublicKey((dir / "rack1.pub").string()), k->public_key);
  EXPECT_FALSE(WriteKeyPair(dir.string(), "rack1", *GenerateKeyPair()));  // exists already
  EXPECT_FALSE(WriteKeyPair(dir.string(), "../escape", *k));
  // Allow-list.
  EXPECT_TRUE(AllowedKeys(dir.string())->empty());
  ASSERT_TRUE(AllowKey(dir.string(), (dir / "rack1.pub").string()));
  EXPECT_EQ(AllowedKeys(dir.string())->count(k->public_key), 1u);
  // A key pair whose halves do not belong together, and junk, are refused.
  auto other = GenerateKeyPair();
  std::ofstream(dir / "mixed.key") << "public-key = \"" << other->public_key << "\"\nsecret-key = \"" << k->secret_key << "\"\n";
  auto mixed = ReadKeyPair((dir / "mixed.key").string());
  ASSERT_FALSE(mixed);
  EXPECT_NE(mixed.error().find("does not belong"), std::string::npos) << mixed.error();
  std::ofstream(dir / "allowed" / "junk.pub") << "public-key = \"short\"\n";
  auto bad = AllowedKeys(dir.string());
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("junk.pub"), std::string::npos) << bad.error();
  fs::remove_all(dir);
}

TEST(Curve, LoopbackEndpoints) {
  EXPECT_TRUE(IsLoopback("tcp://127.0.0.1:5555"));
  EXPECT_TRUE(IsLoopback("tcp://127.3.2.1:1"));
  EXPECT_TRUE(IsLoopback("tcp://localhost:5555"));
  EXPECT_TRUE(IsLoopback("tcp://[::1]:5555"));
  EXPECT_TRUE(IsLoopback("ipc:///tmp/vida.sock"));
  EXPECT_TRUE(IsLoopback("inproc://x"));
  EXPECT_FALSE(IsLoopback("tcp://0.0.0.0:5555"));
  EXPECT_FALSE(IsLoopback("tcp://*:5555"));
  EXPECT_FALSE(IsLoopback("tcp://10.0.0.1:5555"));
  EXPECT_FALSE(IsLoopback("tcp://eth0:5555"));
  EXPECT_FALSE(IsLoopback("tcp://127.0.0.1.evil.com:5555"));
}

}  // namespace
}  // namespace vida::proto
