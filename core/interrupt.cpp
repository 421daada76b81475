#include "core/interrupt.h"

#include "core/output_file.h"

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <thread>
#include <unistd.h>

namespace lambert {

namespace {
std::atomic<bool> g_requested{false};
std::atomic<bool> g_held{false};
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
    std::thread([] {
        using namespace std::chrono_literals;
        while (!g_requested.load()) std::this_thread::sleep_for(20ms);
        std::this_thread::sleep_for(600ms);
        if (g_held.load()) return;
        remove_temporary_outputs();
        std::fputs("\nlambert: interrupted\n", stderr);
        ::_exit(130);
    }).detach();
}

void hold_interrupt_watchdog() { g_held = true; }

bool interrupt_requested() { return g_requested.load(std::memory_order_relaxed); }
void request_interrupt() { g_requested = true; }
void clear_interrupt() { g_requested = false; }

}  // namespace lambert
