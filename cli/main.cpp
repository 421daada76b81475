// lambert: form factors, radiosity and path tracing for diffuse scenes. main() parses, runs one
// subcommand, and maps exceptions to one line on stderr and an exit status:
//   0 success · 1 bad input (InputError: "where: error: what was expected") · 2 internal error
#include "cli/commands.h"
#include "cli/distributed.h"
#include "core/error.h"
#include "core/film.h"
#include "core/interrupt.h"
#include "core/progress.h"

#include <chrono>
#include <cstdio>
#include <cstring>
#include <thread>

#ifndef LAMBERT_VERSION
#define LAMBERT_VERSION "unknown"
#endif

namespace lambert::cli {
void add_common(CLI::App &command, CommonOptions &options) {
    command.add_flag("-q,--quiet", options.quiet, "No progress lines on stderr");
    command.parse_complete_callback([&options] { set_quiet(options.quiet); });
}
}  // namespace lambert::cli

namespace {
/// Under mpirun, rank 0 prints an error that every rank meets (bad input is the same on all);
/// another rank prints only what is its own (and the launcher then ends the job). An error that
/// was not agreed among the ranks (MpiRows::agree) may still be every rank's, as a memory budget
/// the same input exceeds everywhere: such a rank waits up to 3 s for the launcher, which ends
/// the job as soon as rank 0 has failed (with a SIGTERM, which this wait heeds), and prints its
/// error only if it is still running then, so that an error of its own is never lost.
void report(const char *fmt, const std::string &what, bool same_on_every_rank = false) {
    using lambert::cli::Ranks;
    if (Ranks::rank() == 0) {
        std::fprintf(stderr, fmt, what.c_str());
        return;
    }
    if (same_on_every_rank) return;
    for (int waited = 0; waited < 3000 && !lambert::interrupt_requested(); waited += 20)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    if (lambert::interrupt_requested()) return;  // the launcher ended the job: rank 0 has said why
    std::fprintf(Ranks::error_stream(), fmt, ("rank " + std::to_string(Ranks::rank()) + ": " + what).c_str());
}
}  // namespace

int main(int argc, char **argv) {
    using lambert::cli::Ranks;
    Ranks::init(argc, argv);
    if (Ranks::distributed() && argc > 1 && std::strcmp(argv[1], "formfactor") != 0 && std::strcmp(argv[1], "radiosity") != 0 &&
        argv[1][0] != '-') {
        // The other commands do not share their work yet: K copies would write the same files.
        report("%s\n", std::string(argv[1]) + ": error: runs on one process (under mpirun, formfactor and radiosity share the form "
                                                "factors' rows across ranks; run this command without mpirun, or with -np 1)", true);
        return 1;
    }
    CLI::App app{"Lambert: form-factor matrices, radiosity, and path-traced validation of diffuse scenes.\n"
                 "SCENE is a built-in scene (see `lambert scenes`) or a .json, .obj, .vs3, .ply, .off or .stl file."};
    app.set_version_flag("--version", std::string("lambert ") + LAMBERT_VERSION);
    app.require_subcommand(1);
    lambert::cli::register_scenes(app);
    lambert::cli::register_mesh(app);
    lambert::cli::register_formfactor(app);
    lambert::cli::register_radiosity(app);
    lambert::cli::register_pathtrace(app);
    lambert::cli::register_compare(app);
    lambert::cli::register_demo(app);
    lambert::install_interrupt_handlers();
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError &e) {
        if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
        // A flag or argument that cannot be used is bad input: one line naming it, exit status 1.
        std::string what = e.what();
        if (argc > 1 && argv[1][0] != '-' && app.get_subcommands().empty()) {  // `lambert nosuch`
            std::string names;
            for (const CLI::App *sub : app.get_subcommands({})) names += std::string(names.empty() ? "" : ", ") + sub->get_name();
            what = std::string("unknown command '") + argv[1] + "' (expected one of " + names + ")";
        }
        const auto colon = what.find(": ");
        if (what.rfind("-", 0) == 0 && colon != std::string::npos) what.insert(colon + 2, "error: ");
        else what = "lambert: error: " + what;
        report("%s (--help lists the options)\n", what, true);
        return 1;
    } catch (const lambert::InputError &e) {
        report("%s\n", e.what(), true);
        return 1;
    } catch (const lambert::Interrupted &) {
        report("\nlambert: %s\n", "interrupted", true);
        return 130;
    } catch (const lambert::NumericError &e) {
        report("lambert: numerical error: %s\n", e.what());
        return 2;
    } catch (const lambert::ResourceError &e) {
        // An error every rank agreed on (MpiRows::gather) names the rank it came from: printed once.
        report("lambert: error: %s\n", e.what(), std::strncmp(e.what(), "rank ", 5) == 0);
        return 1;
    } catch (const std::exception &e) {
        report("lambert: internal error: %s\n", e.what());
        return 2;
    }
    Ranks::finalize();
    return 0;
}
