#include "core/progress.h"

#include <unistd.h>

#include <cstdio>

namespace toi {
namespace {
std::string format_seconds(double s) {
  if (!(s >= 0) || s > 1e7) return "--:--";
  long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}
}  // namespace

ProgressBar::ProgressBar(std::string label, int64_t total, std::string unit, bool enabled)
    : label_(std::move(label)), unit_(std::move(unit)), total_(total), enabled_(enabled) {
  tty_ = ::isatty(STDERR_FILENO) != 0;
  start_ = last_draw_ = std::chrono::steady_clock::now();
}

ProgressBar::~ProgressBar() {
  if (!finished_) finish();
}

void ProgressBar::advance(int64_t steps) {
  done_ += steps;
  draw(false);
}

void ProgressBar::set_postfix(std::string text) { postfix_ = std::move(text); }

void ProgressBar::finish() {
  if (finished_) return;
  finished_ = true;
  draw(true);
  if (enabled_ && tty_) std::fputc('\n', stderr);
}

void ProgressBar::draw(bool force) {
  if (!enabled_) return;
  auto now = std::chrono::steady_clock::now();
  double elapsed = std::chrono::duration<double>(now - start_).count();
  if (!tty_) {
    int decile = total_ > 0 ? static_cast<int>(10 * done_ / total_) : -1;
    if (!force && decile == last_decile_) return;
    last_decile_ = decile;
  } else if (!force && std::chrono::duration<double>(now - last_draw_).count() < 0.1) {
    return;
  }
  last_draw_ = now;
  double rate = elapsed > 0 ? done_ / elapsed : 0.0;
  double eta = (total_ > 0 && rate > 0) ? (total_ - done_) / rate : -1.0;
  std::string bar;
  if (total_ > 0) {
    const int width = 28;
    int filled = static_cast<int>(width * std::min<double>(1.0, double(done_) / total_));
    bar = "[" + std::string(filled, '#') + std::string(width - filled, '.') + "] ";
  }
  char line[512];
  if (total_ > 0) {
    std::snprintf(line, sizeof line, "%s %s%lld/%lld %s  %.2f %s/s  elapsed %s  ETA %s  %s",
                  label_.c_str(), bar.c_str(), (long long)done_, (long long)total_, unit_.c_str(),
                  rate, unit_.c_str(), format_seconds(elapsed).c_str(),
                  format_seconds(eta).c_str(), postfix_.c_str());
  } else {
    std::snprintf(line, sizeof line, "%s %lld %s  %.2f %s/s  elapsed %s  %s", label_.c_str(),
                  (long long)done_, unit_.c_str(), rate, unit_.c_str(),
                  format_seconds(elapsed).c_str(), postfix_.c_str());
  }
  if (tty_)
    std::fprintf(stderr, "\r\033[K%s", line);
  else
    std::fprintf(stderr, "%s\n", line);
  std::fflush(stderr);
}

}  // namespace toi
