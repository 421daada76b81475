#include "core/output_file.h"

#include "core/error.h"

#include <atomic>
#include <mutex>
#include <set>
#include <system_error>
#include <unistd.h>

namespace lambert {

namespace {
// The temporaries in flight, for the interrupt watchdog (core/interrupt.h) to remove if it has
// to end the process while one is being written.
std::mutex g_temporaries_mutex;
std::set<std::string> g_temporaries;
}  // namespace

void remove_temporary_outputs() {
    std::lock_guard lock(g_temporaries_mutex);
    for (const std::string &t : g_temporaries) ::unlink(t.c_str());
    g_temporaries.clear();
}

OutputFile::OutputFile(std::filesystem::path target) : target_(std::move(target)) {
    static std::atomic<unsigned> counter{0};
    const std::filesystem::path dir = target_.has_parent_path() ? target_.parent_path() : ".";
    if (!std::filesystem::is_directory(dir))
        throw InputError(target_.string(), "output directory '" + dir.string() + "' does not exist");
    std::error_code ec;
    const std::filesystem::file_status status = std::filesystem::status(target_, ec);
    if (!ec && std::filesystem::is_directory(status)) throw InputError(target_.string(), "is a directory; expected a file name");
    if (!ec && std::filesystem::exists(status) && !std::filesystem::is_regular_file(status)) {
        temp_ = target_, in_place_ = true;
        return;
    }
    std::string name = ".";  // built step by step: GCC 12 warns (-Wrestrict, falsely) on "." + std::string
    name += target_.stem().string();
    name += ".tmp" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
    name += target_.extension().string();
    temp_ = dir / name;
    std::lock_guard lock(g_temporaries_mutex);
    g_temporaries.insert(temp_.string());
}

OutputFile::~OutputFile() {
    if (in_place_) return;
    if (!committed_) {
        std::error_code ec;
        std::filesystem::remove(temp_, ec);
    }
    std::lock_guard lock(g_temporaries_mutex);
    g_temporaries.erase(temp_.string());
}

void OutputFile::commit() {
    if (in_place_) {
        committed_ = true;
        return;
    }
    std::error_code ec;
    std::filesystem::rename(temp_, target_, ec);
    if (ec) throw InputError(target_.string(), "cannot write: " + ec.message());
    committed_ = true;
}

void write_text_file(const std::filesystem::path &path, const std::string &text) {
    OutputFile out(path);
    {
        std::ofstream os(out.temp_path(), std::ios::binary);
        os << text;
        os.flush();
        if (!os) throw InputError(path.string(), "cannot write");
    }
    out.commit();
}

void make_output_directory(const std::filesystem::path &dir) {
    std::error_code ec;
    if (std::filesystem::is_directory(dir, ec)) return;
    if (std::filesystem::exists(dir, ec))
        throw InputError(dir.string(), "exists and is not a directory (expected an output directory, or a name that does not exist yet)");
    std::filesystem::create_directories(dir, ec);
    if (ec || !std::filesystem::is_directory(dir)) throw InputError(dir.string(), "cannot create the output directory (" + ec.message() + ")");
}

}  // namespace lambert
