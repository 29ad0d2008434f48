#include "cli/progress_view.h"

#include <unistd.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>

#include "proto/peer_text.h"

namespace vida::cli {

namespace {

// `s` seconds as M:SS or H:MM:SS; --:-- when not known (negative, NaN or beyond 10^7 s).
std::string ClockText(double s) {
  if (!(s >= 0) || s > 1e7) return "--:--";
  const long t = std::lround(s);
  char b[32];
  if (t >= 3600)
    std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(b, sizeof b, "%ld:%02ld", t / 60, t % 60);
  return b;
}

// Guards stderr and stdout lines: the progress view and log lines from any thread.
std::mutex g_log_mu;
// The view whose bar a log line must not share a line with (set while one runs).
std::atomic<ProgressView*> g_view{nullptr};

}  // namespace

ProgressView::ProgressView(const Clock& clock)
    : tty_(isatty(1)), clock_(clock), start_(clock.Monotonic()) {}

void ProgressView::Begin(const std::string& stage, const scheduler::Progress& at) {
  std::lock_guard<std::mutex> l(g_log_mu);
  BreakLine();
  stage_ = stage;
  base_ = at.done + at.failed;
  start_ = clock_.Monotonic();
  last_ = -1e9;
}

void ProgressView::Show(const scheduler::Progress& p, bool final) {
  std::lock_guard<std::mutex> l(g_log_mu);
  const double elapsed = clock_.Monotonic() - start_;
  const long finished = p.done + p.failed - base_;
  const long total = p.total - base_;
  const double rate = elapsed > 0 && finished > 0 ? finished / elapsed : 0;
  const double eta = finished >= total ? 0 : rate > 0 ? (total - finished) / rate : -1;
  // A stage whose line was ended as it stands is not drawn again.
  const std::array<long, 3> state = {finished, total, p.failed};
  if (!open_ && state == shown_) return;
  if (tty_) {
    const int width = 30;
    const int fill = total > 0 ? static_cast<int>(width * finished / total) : width;
    std::string bar(fill, '=');
    if (fill < width) bar += '>' + std::string(width - fill - 1, ' ');
    std::printf(
        "\r%-10s [%s] %ld/%ld done, %ld failed, %ld running | %d worker(s) | %.1f jobs/s | ETA "
        "%s   ",
        stage_.c_str(), bar.c_str(), finished, total, p.failed, p.running, p.workers, rate,
        ClockText(eta).c_str());
    open_ = true;
    shown_ = state;
    if (final) BreakLine();
    std::fflush(stdout);
    return;
  }
  if (!final && elapsed - last_ < 2.0) return;
  last_ = elapsed;
  shown_ = state;
  std::printf("%s %s %ld/%ld done, %ld failed, %ld running, %d worker(s), %.1f jobs/s, ETA %s\n",
              stage_.c_str(), ClockText(elapsed).c_str(), finished, total, p.failed, p.running,
              p.workers, rate, ClockText(eta).c_str());
  std::fflush(stdout);
}

void ProgressView::End() {
  std::lock_guard<std::mutex> l(g_log_mu);
  BreakLine();
}

void ProgressView::BreakLine() {
  if (!open_) return;
  std::printf("\n");
  std::fflush(stdout);
  open_ = false;
}

void LogLine(const std::string& who, const std::string& line) {
  std::lock_guard<std::mutex> l(g_log_mu);
  if (auto* v = g_view.load()) v->BreakLine();
  std::fflush(stdout);  // what stdout holds was written before this line
  std::fprintf(stderr, "vida %s: %s\n", who.c_str(), proto::Printable(line).c_str());
}

void SetLogView(ProgressView* view) { g_view.store(view); }

}  // namespace vida::cli
