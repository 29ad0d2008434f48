// What the campaign commands print as they run: progress lines per stage and log lines
// ("vida scheduler: ...") from any thread, never sharing a line with a bar drawn in place.
#pragma once

#include <array>
#include <string>

#include "engine/common/clock.h"
#include "scheduler/scheduler.h"

namespace vida::cli {

// Progress, one line per stage (the campaign, validation, refinement round 2, IDA round 1, ...):
// on a terminal a bar redrawn in place and ended when the stage ends or a message is logged; a
// plain line every few seconds otherwise. Each stage counts its own jobs (those not finished when
// it began, and those added since) and its ETA is the stage's own: its remaining jobs at its mean
// rate so far, so jobs joining in a later stage never make an earlier ETA jump. Thread-safe:
// each public member but BreakLine takes the log's mutex, and LogLine calls BreakLine holding it.
class ProgressView {
 public:
  // The stage times on `clock` (Monotonic()), which outlives the view.
  explicit ProgressView(const Clock& clock = SystemClock::Default());
  // A new stage begins at progress `at`: the line of the one before is ended.
  void Begin(const std::string& stage, const scheduler::Progress& at);
  // Draws `p` (a bar on a terminal, else a plain line at most every 2 s); `final`: the last, drawn
  // whatever the time and ended.
  void Show(const scheduler::Progress& p, bool final);
  // Ends the line of a bar drawn in place (what is printed next starts a line of its own).
  void End();
  // The same with the log's mutex held (LogLine). REQUIRES: that mutex held.
  void BreakLine();

 private:
  bool tty_;
  bool open_ = false;  // a bar is on the terminal's last line
  std::string stage_ = "campaign";
  long base_ = 0;  // jobs finished before the stage began
  const Clock& clock_;
  double start_;                              // monotonic s: when the stage began
  double last_ = -1e9;                        // s into the stage of the last plain line
  std::array<long, 3> shown_ = {-1, -1, -1};  // finished, total, failed of the last line shown
};

// "vida WHO: LINE" on stderr (LINE escaped: it may hold a peer's text), ending first the bar of
// the view set by SetLogView.
void LogLine(const std::string& who, const std::string& line);
// The view whose bar a log line must not share a line with (null: none). Set while one runs.
void SetLogView(ProgressView* view);

}  // namespace vida::cli
