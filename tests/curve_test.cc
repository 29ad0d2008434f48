#include "proto/curve.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "tests/shared_data.h"

namespace vida::proto {
namespace {

namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  const fs::path p =
      fs::temp_directory_path() / ("vida-curve-" + std::to_string(::getpid()) + "-" + name);
  fs::remove_all(p);
  return p;
}

TEST(Curve, KeyFilesRoundTripAndAreNeverOverwritten) {
  VIDA_REQUIRE(CurveAvailable(), "CURVE in libzmq is absent");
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
  std::ofstream(dir / "mixed.key")
      << "public-key = \"" << other->public_key << "\"\nsecret-key = \"" << k->secret_key << "\"\n";
  fs::permissions(dir / "mixed.key", fs::perms::owner_read | fs::perms::owner_write);
  auto mixed = ReadKeyPair((dir / "mixed.key").string());
  ASSERT_FALSE(mixed);
  EXPECT_NE(mixed.error().find("does not belong"), std::string::npos) << mixed.error();
  std::ofstream(dir / "allowed" / "junk.pub") << "public-key = \"short\"\n";
  auto bad = AllowedKeys(dir.string());
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find("junk.pub"), std::string::npos) << bad.error();
  fs::remove_all(dir);
}

fs::perms Perms(const fs::path& p) { return fs::symlink_status(p).permissions() & fs::perms::mask; }

TEST(Curve, SecretIsNeverWrittenThroughASymbolicLink) {
  VIDA_REQUIRE(CurveAvailable(), "CURVE in libzmq is absent");
  const fs::path dir = Scratch("link");
  fs::create_directory(dir);
  fs::permissions(dir, fs::perms::owner_all);
  // A dangling link planted where the secret goes: following it would put the secret at its target.
  fs::create_symlink(dir / "stolen", dir / "rack1.key");
  auto path = WriteKeyPair(dir.string(), "rack1", *GenerateKeyPair());
  ASSERT_FALSE(path);
  EXPECT_NE(path.error().find("rack1.key: is a symbolic link"), std::string::npos) << path.error();
  EXPECT_FALSE(fs::exists(dir / "stolen"));
  // The public half is replaced, not written through a link either.
  fs::remove(dir / "rack1.key");
  fs::create_symlink(dir / "stolen.pub", dir / "rack1.pub");
  ASSERT_TRUE(WriteKeyPair(dir.string(), "rack1", *GenerateKeyPair()));
  EXPECT_FALSE(fs::exists(dir / "stolen.pub"));
  EXPECT_FALSE(fs::is_symlink(dir / "rack1.pub"));
  fs::remove_all(dir);
}

TEST(Curve, RelativeNewKeysFolderIsMade) {
  VIDA_REQUIRE(CurveAvailable(), "CURVE in libzmq is absent");
  const fs::path here = Scratch("relative");
  fs::create_directories(here);
  const fs::path old = fs::current_path();
  fs::current_path(here);
  auto path = WriteKeyPair("fresh", "a", *GenerateKeyPair());
  fs::current_path(old);
  ASSERT_TRUE(path) << path.error();
  EXPECT_EQ(*path, "fresh/a.key");
  EXPECT_TRUE(fs::exists(here / "fresh" / "a.pub"));
  EXPECT_EQ(Perms(here / "fresh"), fs::perms::owner_all);
  fs::remove_all(here);
}

TEST(Curve, KeysFolderIsPrivateWhateverTheUmask) {
  VIDA_REQUIRE(CurveAvailable(), "CURVE in libzmq is absent");
  const fs::path dir = Scratch("umask") / "keys";
  const mode_t old = ::umask(0);
  auto path = WriteKeyPair(dir.string(), "scheduler", *GenerateKeyPair());
  auto allowed = AllowKey((Scratch("umask2") / "keys").string(), (dir / "scheduler.pub").string());
  ::umask(old);
  ASSERT_TRUE(path) << path.error();
  ASSERT_TRUE(allowed) << allowed.error();
  EXPECT_EQ(Perms(dir), fs::perms::owner_all);
  EXPECT_EQ(Perms(dir / "scheduler.key"), fs::perms::owner_read | fs::perms::owner_write);
  EXPECT_EQ(Perms(fs::path(*allowed).parent_path()), fs::perms::owner_all);
  EXPECT_EQ(Perms(fs::path(*allowed).parent_path().parent_path()), fs::perms::owner_all);
  fs::remove_all(dir.parent_path());
  fs::remove_all(Scratch("umask2"));
}

TEST(Curve, ExposedSecretsAndWritableFoldersAreRefused) {
  VIDA_REQUIRE(CurveAvailable(), "CURVE in libzmq is absent");
  const fs::path dir = Scratch("exposed");
  auto path = WriteKeyPair(dir.string(), "w1", *GenerateKeyPair());
  ASSERT_TRUE(path) << path.error();
  ASSERT_TRUE(AllowKey(dir.string(), (dir / "w1.pub").string()));
  ASSERT_TRUE(ReadKeyPair(*path));
  ASSERT_TRUE(AllowedKeys(dir.string()));
  fs::permissions(*path, fs::perms::group_read | fs::perms::others_read, fs::perm_options::add);
  auto readable = ReadKeyPair(*path);
  ASSERT_FALSE(readable);
  EXPECT_NE(readable.error().find("w1.key: readable or writable by group or others (mode 0644)"),
            std::string::npos)
      << readable.error();
  fs::permissions(*path, fs::perms::owner_read | fs::perms::owner_write);
  fs::permissions(dir, fs::perms::all);
  auto open_dir = ReadKeyPair(*path);
  ASSERT_FALSE(open_dir);
  EXPECT_NE(open_dir.error().find("writable by group or others (mode 0777)"), std::string::npos)
      << open_dir.error();
  EXPECT_FALSE(WriteKeyPair(dir.string(), "w2", *GenerateKeyPair()));
  fs::permissions(dir, fs::perms::owner_all);
  fs::permissions(dir / "allowed", fs::perms::group_write, fs::perm_options::add);
  auto list = AllowedKeys(dir.string());
  ASSERT_FALSE(list);
  EXPECT_NE(list.error().find("allowed: writable by group or others"), std::string::npos)
      << list.error();
  fs::remove_all(dir);
}

TEST(Curve, KeysFolderBehindAnotherUsersLinkIsRefused) {
  VIDA_REQUIRE(CurveAvailable(), "CURVE in libzmq is absent");
  VIDA_REQUIRE(::geteuid() == 0, "root (to make a link owned by another user) is absent");
  const fs::path real = Scratch("real"), link = Scratch("link-keys");
  auto path = WriteKeyPair(real.string(), "w1", *GenerateKeyPair());
  ASSERT_TRUE(path) << path.error();
  fs::create_directory_symlink(real, link);
  ASSERT_TRUE(ReadKeyPair((link / "w1.key").string()));  // root's own link is trusted
  ASSERT_EQ(::lchown(link.c_str(), 65534, 65534), 0);
  auto k = ReadKeyPair((link / "w1.key").string());
  ASSERT_FALSE(k);
  EXPECT_NE(k.error().find("a symbolic link owned by another user (uid 65534)"), std::string::npos)
      << k.error();
  // Nor a folder someone else owns (they could swap the files in it).
  ASSERT_EQ(::chown(real.c_str(), 65534, 65534), 0);
  auto theirs = ReadKeyPair(*path);
  ASSERT_FALSE(theirs);
  EXPECT_NE(theirs.error().find("owned by another user (uid 65534), not trusted as a keys folder"),
            std::string::npos)
      << theirs.error();
  fs::remove(link);
  fs::remove_all(real);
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
