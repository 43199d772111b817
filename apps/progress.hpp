// jamkit::apps::Progress (the CLI's) — progress for long work: a live line on a terminal, plain lines at
// most every line_interval_s otherwise (logs, CI), nothing with quiet. Call update() as often
// as there is news (it prints only when due); the environment variable
// JAMKIT_PROGRESS_INTERVAL (seconds) overrides the plain-line interval.
//
//   apps::Progress bar("generate", total_states, apps::Verbosity::normal);
//   bar.update(k, fmt::format("<xi_n> = {:.2e}", xi));
//   bar.finish("12 states");         // "generate: done in 12.3s 12 states"
//   bar.interrupted("3 states");     // "generate: interrupted after 4.5s 3 states"
#pragma once

#include <chrono>
#include <cstddef>
#include <string>

namespace jamkit::apps {

enum class Verbosity { quiet, normal, verbose };

class Progress {
 public:
  // total = 0 when unknown (shows a counter instead of a bar).
  Progress(std::string label, std::size_t total, Verbosity v, double line_interval_s = 10.0);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void update(std::size_t done, const std::string& message = "");
  void finish(const std::string& message = "");
  // The work stopped before it was done (a signal): says so instead of "done".
  void interrupted(const std::string& message = "");

 private:
  std::string label_;
  std::size_t total_;
  Verbosity verbosity_;
  double interval_s_;
  bool tty_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_line_, last_live_;
  void end(const char* what, const std::string& message);
};

}  // namespace jamkit::apps
