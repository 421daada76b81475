// Interruption: SIGINT (Ctrl-C) and SIGTERM set a flag that long loops poll with
// check_interrupt(), which throws Interrupted; main() catches it, and since every output is
// written to a temporary name and renamed only when complete, nothing partial is left under
// the requested name. A second signal ends the process at once, and so does a watchdog when
// the work has not stopped 0.6 s after the first (a dense LU, say, has no point to stop at):
// it removes the temporaries of outputs being written and exits with status 130. Writing what
// --keep-partial keeps is given all the time it needs (hold_interrupt_watchdog()).
#pragma once

#include <stdexcept>

namespace lambert {

class Interrupted : public std::runtime_error {
  public:
    Interrupted() : std::runtime_error("interrupted") {}
};

/// Installs the SIGINT and SIGTERM handlers (main() does, once).
void install_interrupt_handlers();
bool interrupt_requested();
/// Throws Interrupted once a signal has arrived.
inline void check_interrupt() {
    if (interrupt_requested()) throw Interrupted();
}
/// The run has stopped and is writing its partial result: the watchdog waits.
void hold_interrupt_watchdog();
/// As a signal would (tests).
void request_interrupt();
void clear_interrupt();

}  // namespace lambert
