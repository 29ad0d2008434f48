// The one-writer rule of a campaign database, enforced: an advisory exclusive lock that the
// scheduler (or a stage command that writes) holds for its whole life, taken before anything
// is written. It is flock(2) on the database file itself, so it follows the file, not the name
// given: a symlink or a hard link to a locked database is refused too. Its holder is named
// ("vida scheduler pid 1234 (started 2026-12-15 12:40:01 UTC)") in the file DB.lock, read when
// a second writer is refused (without it: "another vida process"); DB.lock is a note, not the
// lock, so moving or deleting it lets nobody in.
//
// The kernel drops the lock when its process ends, however it ends: kill -9 does not block the
// next run. flock and SQLite's fcntl locks are independent on Linux (flock is emulated with
// fcntl locks on NFS), but closing any fd of a file drops the process's fcntl locks on it: a
// DatabaseLock must outlive every Store that has its file open (declare it first). After
// Store::Archive has renamed the file, the lock is on the archived file: take a new one on the
// path before a new store is made there. Readers (vida status, vida report) do not take it.
// Not thread-safe.
#pragma once

#include <memory>
#include <string>

#include "engine/common/clock.h"
#include "engine/common/expected.h"
#include "store/store.h"

namespace vida::store {

class DatabaseLock {
 public:
  // Locks `db_path` for `holder` (e.g. "vida scheduler"). ":memory:" needs no lock. On failure
  // `*failure` says whether another process holds it (kBadInput: the user started a second
  // writer) or the file could not be opened or the holder's note written (kSystem: read-only
  // or full disk, ...). Creates `db_path` (empty) if it does not exist. The note's "started"
  // time is `clock`'s wall time.
  static Expected<std::unique_ptr<DatabaseLock>> Acquire(
      const std::string& db_path, const std::string& holder, OpenFailure* failure = nullptr,
      const Clock& clock = SystemClock::Default());
  ~DatabaseLock();
  DatabaseLock(const DatabaseLock&) = delete;
  DatabaseLock& operator=(const DatabaseLock&) = delete;

 private:
  explicit DatabaseLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace vida::store
