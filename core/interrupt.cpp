#include "core/interrupt.h"

#include <atomic>
#include <csignal>

namespace lambert {

namespace {
std::atomic<bool> g_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void on_signal(int signal) {
    if (g_requested.exchange(true)) {  // the second one: stop now
        std::signal(signal, SIG_DFL);
        std::raise(signal);
    }
}
}  // namespace

void install_interrupt_handlers() {
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
}

bool interrupt_requested() { return g_requested.load(std::memory_order_relaxed); }
void request_interrupt() { g_requested = true; }
void clear_interrupt() { g_requested = false; }

}  // namespace lambert
