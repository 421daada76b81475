#include "core/progress.h"

#include <cstdio>

namespace lambert {

namespace {
std::atomic<bool> g_quiet{false};
std::int64_t ns_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - start).count();
}
}  // namespace

void set_quiet(bool q) { g_quiet = q; }
bool quiet() { return g_quiet; }

Progress::Progress(std::string label, std::uint64_t total, bool enabled)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()),
      next_draw_ns_(1'000'000'000), enabled_(enabled) {}

Progress::~Progress() { finish(); }

void Progress::advance(std::uint64_t n) {
    const std::uint64_t done = done_.fetch_add(n) + n;
    if (g_quiet || !enabled_) return;
    const std::int64_t now = ns_since(start_);
    std::int64_t next = next_draw_ns_.load();
    if (now < next || !next_draw_ns_.compare_exchange_strong(next, now + 100'000'000)) return;
    std::lock_guard lock(draw_mutex_);
    draw(done, false);
}

void Progress::draw(std::uint64_t done, bool final) {
    const double elapsed = ns_since(start_) * 1e-9;
    const double fraction = total_ ? static_cast<double>(done) / total_ : 1.0;
    const double eta = fraction > 0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
    if (total_)
        std::fprintf(stderr, "\r%s: %3.0f%% (%llu/%llu), %.1f s", label_.c_str(), 100.0 * fraction,
                     static_cast<unsigned long long>(done), static_cast<unsigned long long>(total_), elapsed);
    else
        std::fprintf(stderr, "\r%s: %llu done, %.1f s", label_.c_str(), static_cast<unsigned long long>(done), elapsed);
    if (!rate_unit_.empty() && elapsed > 0)
        std::fprintf(stderr, ", %.3g M %s/s", done * rate_per_step_ / elapsed * 1e-6, rate_unit_.c_str());
    if (!final && total_) std::fprintf(stderr, ", eta %.1f s   ", eta);
    else std::fprintf(stderr, "            \n");
    std::fflush(stderr);
    shown_ = true;
}

void Progress::finish() {
    std::lock_guard lock(draw_mutex_);
    if (finished_) return;
    finished_ = true;
    if (shown_ && !g_quiet) draw(done_.load(), true);
}

}  // namespace lambert
