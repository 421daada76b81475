// lambert: form factors, radiosity and path tracing for diffuse scenes. main() parses, runs one
// subcommand, and maps exceptions to one line on stderr and an exit status:
//   0 success · 1 bad input (InputError: "where: error: what was expected") · 2 internal error
#include "cli/commands.h"
#include "core/error.h"
#include "core/film.h"
#include "core/interrupt.h"
#include "core/progress.h"

#include <cstdio>

#ifndef LAMBERT_VERSION
#define LAMBERT_VERSION "unknown"
#endif

namespace lambert::cli {
void add_common(CLI::App &command, CommonOptions &options) {
    command.add_flag("-q,--quiet", options.quiet, "No progress lines on stderr");
    command.parse_complete_callback([&options] { set_quiet(options.quiet); });
}
}  // namespace lambert::cli

int main(int argc, char **argv) {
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
        std::fprintf(stderr, "%s (--help lists the options)\n", what.c_str());
        return 1;
    } catch (const lambert::InputError &e) {
        std::fprintf(stderr, "%s\n", e.what());
        return 1;
    } catch (const lambert::Interrupted &) {
        std::fprintf(stderr, "\nlambert: interrupted\n");
        return 130;
    } catch (const lambert::NumericError &e) {
        std::fprintf(stderr, "lambert: numerical error: %s\n", e.what());
        return 2;
    } catch (const lambert::ResourceError &e) {
        std::fprintf(stderr, "lambert: error: %s\n", e.what());
        return 1;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "lambert: internal error: %s\n", e.what());
        return 2;
    }
    return 0;
}
