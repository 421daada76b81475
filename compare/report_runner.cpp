// Runs compare/report.py, compiled into the executable (generated/report_script.cpp), on OUTDIR.
#include "compare/compare.h"
#include "core/error.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

extern "C" char **environ;

namespace lambert::compare {

extern const char *const kReportScript;

void write_report(const std::filesystem::path &dir) {
    const std::filesystem::path script = dir / ".report.py";
    {
        std::ofstream os(script, std::ios::binary);
        os << kReportScript;
        if (!os) throw InputError(script.string(), "cannot write the report generator");
    }
    const char *python_env = std::getenv("LAMBERT_PYTHON");
    const std::string python = python_env && *python_env ? python_env : "/usr/bin/python3";
    std::vector<std::string> args{python, script.string(), dir.string()};
    std::vector<char *> argv;
    for (std::string &a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = 0;
    const int spawned = posix_spawnp(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ);
    int status = 0;
    if (spawned == 0) waitpid(pid, &status, 0);
    std::filesystem::remove(script);
    if (spawned != 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0)
        throw ResourceError("report.html: the report generator (" + python +
                            " with matplotlib and numpy: Debian's python3-matplotlib, python3-numpy; LAMBERT_PYTHON names another) failed; "
                            "metrics.json and the images are in " + dir.string());
}

}  // namespace lambert::compare
