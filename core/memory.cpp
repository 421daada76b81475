#include "core/memory.h"

#include "core/error.h"

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace lambert {

std::size_t available_memory() {
    std::ifstream in("/proc/meminfo");
    std::string key;
    std::size_t value;
    std::string unit;
    while (in >> key >> value >> unit)
        if (key == "MemAvailable:") return value * 1024;
    return 0;
}

std::size_t peak_resident_bytes() {
    std::ifstream status("/proc/self/status");
    std::string line;
    while (std::getline(status, line))
        if (line.rfind("VmHWM:", 0) == 0) return static_cast<std::size_t>(std::strtoull(line.c_str() + 6, nullptr, 10)) * 1024;
    return 0;
}

bool reset_peak_resident() {
    std::ofstream clear("/proc/self/clear_refs");
    clear << "5";
    clear.flush();
    return static_cast<bool>(clear);
}

std::size_t memory_budget(std::size_t limit) {
    if (limit > 0) return limit;
    return static_cast<std::size_t>(0.8 * static_cast<double>(available_memory()));
}

std::string format_bytes(double bytes) {
    char buf[32];
    if (bytes >= 1e9) std::snprintf(buf, sizeof buf, "%.2f GB", bytes * 1e-9);
    else std::snprintf(buf, sizeof buf, "%.1f MB", bytes * 1e-6);
    return buf;
}

void check_allocation(std::size_t bytes, std::size_t budget, const std::string &what, const std::string &advice) {
    if (budget > 0 && bytes > budget)
        throw ResourceError(what + " needs " + format_bytes(double(bytes)) + ", more than the " + format_bytes(double(budget)) +
                            " memory budget; " + advice);
}

}  // namespace lambert
