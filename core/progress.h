// Progress: one line on stderr for long work ("meshing: 45% (450/1000), 1.2 s, eta 1.5 s"; with
// no known total, "rendering: 450 done, 1.2 s"),
// shown only once the work has run for a second, redrawn in place at most ten times a second on
// a terminal, and where stderr is not one (a log), a whole line every ten seconds; silent when
// set_quiet(true). Safe to advance from many threads.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>

namespace lambert {

void set_quiet(bool quiet);
bool quiet();

class Progress {
  public:
    Progress(std::string label, std::uint64_t total, bool enabled = true);
    ~Progress();
    void advance(std::uint64_t n = 1);
    /// Also show a rate: each step is `per_step` of `unit` ("samples": "2.1 M samples/s").
    void show_rate(std::string unit, double per_step) {
        rate_unit_ = std::move(unit);
        rate_per_step_ = per_step;
    }
    /// Ends the line (prints the final state if anything was shown).
    void finish();

  private:
    void draw(std::uint64_t done, bool final);
    std::string label_, rate_unit_;
    double rate_per_step_ = 0;
    std::uint64_t total_;
    std::atomic<std::uint64_t> done_{0};
    std::chrono::steady_clock::time_point start_;
    std::atomic<std::int64_t> next_draw_ns_;
    std::mutex draw_mutex_;
    bool enabled_, shown_ = false, finished_ = false;
};

}  // namespace lambert
