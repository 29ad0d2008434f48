#include "store/lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

namespace vida::store {

namespace {

std::string Utc(double wall_s) {
  const std::time_t t = static_cast<std::time_t>(wall_s);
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

Expected<std::unique_ptr<DatabaseLock>> DatabaseLock::Acquire(const std::string& db_path,
                                                              const std::string& holder,
                                                              OpenFailure* failure,
                                                              const Clock& clock) {
  auto fail = [&](OpenFailure kind, std::string message) {
    if (failure) *failure = kind;
    return Error{std::move(message)};
  };
  if (db_path == ":memory:") return std::unique_ptr<DatabaseLock>(new DatabaseLock(-1));
  // The database file itself (made empty if new: SQLite takes an empty file for a new
  // database), so that a symlink, a hard link or a moved DB.lock all meet the same lock.
  const int fd = open(db_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    const int e = errno;
    return fail(e == ENOENT || e == EISDIR ? OpenFailure::kBadInput : OpenFailure::kSystem,
                db_path + ": cannot open it to lock it: " + std::strerror(e));
  }
  const std::string path = db_path + ".lock";
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    const int e = errno;
    close(fd);  // SQLite has not opened the file yet: no fcntl lock of this process to lose
    if (e != EWOULDBLOCK)
      return fail(OpenFailure::kSystem, db_path + ": cannot lock: " + std::strerror(e));
    const int note = open(path.c_str(), O_RDONLY | O_CLOEXEC);
    const std::string who = note >= 0 ? ReadHolder(note) : "";
    if (note >= 0) close(note);
    return fail(OpenFailure::kBadInput,
                db_path + " is in use by " + (who.empty() ? "another vida process" : who) +
                    "; a campaign database has one writer (stop it first, or give another --db)");
  }
  const std::string line =
      holder + " pid " + std::to_string(getpid()) + " (started " + Utc(clock.Wall()) + ")\n";
  const int note = open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (note < 0 || write(note, line.data(), line.size()) != static_cast<ssize_t>(line.size())) {
    const int e = errno;
    if (note >= 0) close(note);
    close(fd);
    return fail(OpenFailure::kSystem,
                path + ": cannot write the holder's name: " + std::strerror(e));
  }
  close(note);
  return std::unique_ptr<DatabaseLock>(new DatabaseLock(fd));
}

DatabaseLock::~DatabaseLock() {
  // Releases the flock. Closing any fd of a file drops this process's fcntl locks on it, SQLite's
  // too: the lock goes after the Store that has the file open.
  if (fd_ >= 0) close(fd_);
}

}  // namespace vida::store
