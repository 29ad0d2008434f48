#include "store/lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace vida::store {

namespace {

std::string UtcNow() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[40];
  std::strftime(b, sizeof b, "%Y-%m-%d %H:%M:%S UTC", &tm);
  return b;
}

// The holder's line, as the holder wrote it (it may still be writing it: then "").
std::string ReadHolder(int fd) {
  char b[256];
  const ssize_t n = pread(fd, b, sizeof b - 1, 0);
  if (n <= 0) return "";
  std::string s(b, static_cast<size_t>(n));
  while (!s.empty() && (s.back() == '\n' || s.back() == '\0')) s.pop_back();
  return s;
}

}  // namespace

Expected<std::unique_ptr<DatabaseLock>> DatabaseLock::Acquire(const std::string& db_path, const std::string& holder,
                                                             OpenFailure* failure) {
  auto fail = [&](OpenFailure kind, std::string message) {
    if (failure) *failure = kind;
    return Error{std::move(message)};
  };
  if (db_path == ":memory:") return std::unique_ptr<DatabaseLock>(new DatabaseLock(-1));
  const std::string path = db_path + ".lock";
  const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int e = errno;
    return fail(e == ENOENT ? OpenFailure::kBadInput : OpenFailure::kSystem,
                path + ": cannot create the lock file of " + db_path + ": " + std::strerror(e));
  }
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    const std::string who = e == EWOULDBLOCK ? ReadHolder(fd) : "";
    close(fd);
    if (e != EWOULDBLOCK) return fail(OpenFailure::kSystem, path + ": cannot lock: " + std::strerror(e));
    return fail(OpenFailure::kBadInput, db_path + " is in use by " + (who.empty() ? "another vida process" : who) +
                                            "; a campaign database has one writer (stop it first, or give another --db)");
  }
  const std::string line = holder + " pid " + std::to_string(getpid()) + " (started " + UtcNow() + ")\n";
  if (ftruncate(fd, 0) != 0 || pwrite(fd, line.data(), line.size(), 0) != static_cast<ssize_t>(line.size())) {
    const int e = errno;
    close(fd);
    return fail(OpenFailure::kSystem, path + ": cannot write the lock file: " + std::strerror(e));
  }
  return std::unique_ptr<DatabaseLock>(new DatabaseLock(fd));
}

DatabaseLock::~DatabaseLock() {
  if (fd_ >= 0) close(fd_);  // releases the flock
}

}  // namespace vida::store
