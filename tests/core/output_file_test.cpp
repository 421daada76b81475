// OutputFile: results appear whole or not at all, and a device or pipe given as the target is
// written in place rather than replaced.
#include "core/error.h"
#include "core/output_file.h"
#include "test_util.h"

#include <catch2/catch.hpp>

#include <fstream>
#include <iterator>
#include <sys/stat.h>

using namespace lambert;

TEST_CASE("output file: written under a temporary name, renamed into place, nothing else left", "[core]") {
    const test::TempDir dir;
    write_text_file(dir / "a.txt", "first");
    write_text_file(dir / "a.txt", "second");  // an existing regular file is replaced
    std::ifstream in(dir / "a.txt");
    REQUIRE(std::string(std::istreambuf_iterator<char>(in), {}) == "second");
    int files = 0;
    for ([[maybe_unused]] const auto &entry : std::filesystem::directory_iterator(dir.path)) ++files;
    REQUIRE(files == 1);
    {
        OutputFile out(dir / "b.txt");  // abandoned before commit: neither it nor its temporary stays
        std::ofstream(out.temp_path()) << "partial";
    }
    REQUIRE(!std::filesystem::exists(dir / "b.txt"));
    files = 0;
    for ([[maybe_unused]] const auto &entry : std::filesystem::directory_iterator(dir.path)) ++files;
    REQUIRE(files == 1);
}

TEST_CASE("output file: a device is written in place, not renamed over", "[core]") {
    // Renamed over, /dev/null became a regular file (as root, `-o /dev/null`).
    struct stat before {};
    REQUIRE(::stat("/dev/null", &before) == 0);
    REQUIRE(S_ISCHR(before.st_mode));
    write_text_file("/dev/null", "discarded");
    struct stat after {};
    REQUIRE(::stat("/dev/null", &after) == 0);
    REQUIRE(S_ISCHR(after.st_mode));
    REQUIRE(after.st_rdev == before.st_rdev);
}

TEST_CASE("output file: a directory as the target is an error that names it", "[core]") {
    const test::TempDir dir;
    std::filesystem::create_directory(dir / "d");
    try {
        write_text_file(dir / "d", "x");
        FAIL("no error for a directory");
    } catch (const InputError &e) {
        REQUIRE(e.where() == (dir / "d").string());
        REQUIRE(e.message().find("directory") != std::string::npos);
    }
}
