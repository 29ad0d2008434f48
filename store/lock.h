// The one-writer rule of a campaign database, enforced: an advisory exclusive lock that the
// scheduler (or a stage command that writes) holds for its whole life, taken before anything
// is written. It is flock(2) on the file DB.lock, which also names its holder ("vida scheduler
// pid 1234 (started 2026-12-15 12:40:01 UTC)"), so a second writer is refused with that name.
//
// The kernel drops the lock when its process ends, however it ends: a DB.lock left behind by
// kill -9 does not block the next run (the file is kept, never deleted: deleting it would let
// two processes lock two different files). A separate file rather than the database itself, so
// that SQLite's own fcntl locks on the database stay independent of it (flock is emulated with
// fcntl locks on NFS). Readers (vida status, vida report) do not take it. Not thread-safe.
#pragma once

#include <memory>
#include <string>

#include "engine/common/expected.h"
#include "store/store.h"

namespace vida::store {

class DatabaseLock {
 public:
  // Locks `db_path` for `holder` (e.g. "vida scheduler"). ":memory:" needs no lock. On failure
  // `*failure` says whether another process holds it (kBadInput: the user started a second
  // writer) or the lock file could not be made (kSystem: read-only or full disk, ...).
  static Expected<std::unique_ptr<DatabaseLock>> Acquire(const std::string& db_path, const std::string& holder,
                                                        OpenFailure* failure = nullptr);
  ~DatabaseLock();
  DatabaseLock(const DatabaseLock&) = delete;
  DatabaseLock& operator=(const DatabaseLock&) = delete;

 private:
  explicit DatabaseLock(int fd) : fd_(fd) {}
  int fd_ = -1;
};

}  // namespace vida::store
