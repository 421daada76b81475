// Memory guard: checks an allocation that grows with n² (or with the image size) against the
// memory available before making it, and stops with a message naming the way around it.
#pragma once

#include <cstddef>
#include <string>

namespace lambert {

/// MemAvailable from /proc/meminfo in bytes (0 if unknown).
std::size_t available_memory();
/// The budget: `limit` if > 0 (a --max-memory flag), else 80 % of available_memory().
std::size_t memory_budget(std::size_t limit = 0);
/// Throws ResourceError "<what> needs X GB, more than the Y GB budget; <advice>" when bytes > budget.
void check_allocation(std::size_t bytes, std::size_t budget, const std::string &what, const std::string &advice);
/// The process's peak resident memory (VmHWM) in bytes, 0 where /proc does not say.
std::size_t peak_resident_bytes();
/// Starts the peak over from the memory resident now (Linux ≥ 4.0; a benchmark measuring one
/// case after another); false where the kernel does not allow it.
bool reset_peak_resident();
/// "1.23 GB"
std::string format_bytes(double bytes);

}  // namespace lambert
