#include "progress.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>

#include <fmt/format.h>

namespace jamkit::apps {

namespace {

// JAMKIT_PROGRESS_INTERVAL (seconds, >= 0) when set and valid, else the default.
double interval_from_env(double fallback) {
  const char* e = std::getenv("JAMKIT_PROGRESS_INTERVAL");
  if (e == nullptr || *e == '\0') return fallback;
  char* end = nullptr;
  const double v = std::strtod(e, &end);
  return end != e && *end == '\0' && v >= 0.0 ? v : fallback;
}

constexpr double kLiveInterval = 0.2;  // seconds between redraws of the terminal line

}  // namespace

Progress::Progress(std::string label, std::size_t total, Verbosity v, double line_interval_s)
    : label_(std::move(label)),
      total_(total),
      verbosity_(v),
      interval_s_(interval_from_env(line_interval_s)),
      tty_(::isatty(STDERR_FILENO) != 0),
      start_(std::chrono::steady_clock::now()),
      last_line_(start_),
      last_live_(start_ - std::chrono::hours(1)) {}

Progress::~Progress() {
  if (!finished_ && tty_ && verbosity_ != Verbosity::quiet) std::fputs("\n", stderr);
}

void Progress::update(std::size_t done, const std::string& message) {
  if (verbosity_ == Verbosity::quiet) return;
  const auto now = std::chrono::steady_clock::now();
  const double t = std::chrono::duration<double>(now - start_).count();
  if (tty_) {
    if (std::chrono::duration<double>(now - last_live_).count() < kLiveInterval) return;
    last_live_ = now;
    std::string bar;
    if (total_ > 0) {
      constexpr int width = 30;
      const double frac = std::min(1.0, static_cast<double>(done) / static_cast<double>(total_));
      const int filled = static_cast<int>(frac * width);
      bar = fmt::format("[{}{}] {}/{}", std::string(static_cast<std::size_t>(filled), '#'),
                        std::string(static_cast<std::size_t>(width - filled), '.'), done, total_);
    } else {
      bar = fmt::format("{}", done);
    }
    fmt::print(stderr, "\r\033[K{} {} {:.1f}s {}", label_, bar, t, message);
    std::fflush(stderr);
    return;
  }
  if (std::chrono::duration<double>(now - last_line_).count() >= interval_s_) {
    last_line_ = now;
    if (total_ > 0) fmt::print(stderr, "{}: {}/{} after {:.1f}s {}\n", label_, done, total_, t, message);
    else fmt::print(stderr, "{}: {} after {:.1f}s {}\n", label_, done, t, message);
  }
}

void Progress::finish(const std::string& message) { end("done in", message); }

void Progress::interrupted(const std::string& message) { end("interrupted after", message); }

void Progress::end(const char* what, const std::string& message) {
  if (finished_) return;
  finished_ = true;
  if (verbosity_ == Verbosity::quiet) return;
  const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (tty_) std::fputs("\r\033[K", stderr);
  fmt::print(stderr, "{}: {} {:.1f}s {}\n", label_, what, t, message);
}

}  // namespace jamkit::apps
