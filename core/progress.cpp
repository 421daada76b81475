#include "core/progress.h"

#include <cstdio>
#include <unistd.h>

namespace lambert {

namespace {
std::atomic<bool> g_quiet{false};
// A terminal gets one line redrawn in place ten times a second; a log (stderr redirected) gets
// a whole line every ten seconds instead of a stream of carriage returns.
bool stderr_is_terminal() {
    static const bool tty = isatty(fileno(stderr)) != 0;
    return tty;
}
constexpr std::int64_t kFirstDrawNs = 1'000'000'000;
std::int64_t redraw_interval_ns() { return stderr_is_terminal() ? 100'000'000 : 10'000'000'000; }
std::int64_t ns_since(std::chrono::steady_clock::time_point start) {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - start).count();
}
}  // namespace

void set_quiet(bool q) { g_quiet = q; }
bool quiet() { return g_quiet; }

Progress::Progress(std::string label, std::uint64_t total, bool enabled)
    : label_(std::move(label)), total_(total), start_(std::chrono::steady_clock::now()),
      next_draw_ns_(kFirstDrawNs), enabled_(enabled) {}

Progress::~Progress() { finish(); }

void Progress::advance(std::uint64_t n) {
    const std::uint64_t done = done_.fetch_add(n) + n;
    if (g_quiet || !enabled_) return;
    const std::int64_t now = ns_since(start_);
    std::int64_t next = next_draw_ns_.load();
    if (now < next || !next_draw_ns_.compare_exchange_strong(next, now + redraw_interval_ns())) return;
    std::lock_guard lock(draw_mutex_);
    draw(done, false);
}

void Progress::draw(std::uint64_t done, bool final) {
    const double elapsed = ns_since(start_) * 1e-9;
    const double fraction = total_ ? static_cast<double>(done) / total_ : 1.0;
    const double eta = fraction > 0 ? elapsed * (1.0 - fraction) / fraction : 0.0;
    const bool tty = stderr_is_terminal();
    if (tty) std::fputc('\r', stderr);
    if (total_)
        std::fprintf(stderr, "%s: %3.0f%% (%llu/%llu), %.1f s", label_.c_str(), 100.0 * fraction,
                     static_cast<unsigned long long>(done), static_cast<unsigned long long>(total_), elapsed);
    else
        std::fprintf(stderr, "%s: %llu done, %.1f s", label_.c_str(), static_cast<unsigned long long>(done), elapsed);
    if (!rate_unit_.empty() && elapsed > 0)
        std::fprintf(stderr, ", %.3g M %s/s", done * rate_per_step_ / elapsed * 1e-6, rate_unit_.c_str());
    if (!final && total_) std::fprintf(stderr, ", eta %.1f s", eta);
    if (tty) std::fputs(final ? "            \n" : "   ", stderr);
    else std::fputc('\n', stderr);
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
