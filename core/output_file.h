// OutputFile: write a result under a temporary name beside its target, then rename it into
// place, so that a failed or interrupted run never leaves a truncated file where a result is
// expected. The temporary keeps the target's extension (image writers choose the format by it).
// A target that exists and is not a regular file (/dev/null, /dev/stdout, a pipe) is written in
// place: renamed over, a device node would be replaced by a regular file.
#pragma once

#include <filesystem>
#include <fstream>

namespace lambert {

class OutputFile {
  public:
    explicit OutputFile(std::filesystem::path target);
    OutputFile(const OutputFile &) = delete;
    OutputFile &operator=(const OutputFile &) = delete;
    /// Removes the temporary file unless commit() succeeded.
    ~OutputFile();

    const std::filesystem::path &temp_path() const { return temp_; }
    const std::filesystem::path &target() const { return target_; }
    /// Renames the temporary onto the target. Throws InputError naming the target on failure.
    void commit();

  private:
    std::filesystem::path target_, temp_;
    bool committed_ = false;
    bool in_place_ = false;  // the target is a device or pipe: temp_ is the target itself
};

/// Removes every OutputFile temporary still open (the interrupt watchdog, before it ends the process).
void remove_temporary_outputs();

/// Makes an output directory and its missing parents (nothing when it is a directory already).
/// Throws InputError naming it when it exists and is not a directory, or cannot be made.
void make_output_directory(const std::filesystem::path &dir);

/// Writes `text` to `path` atomically. Throws InputError naming the path on failure.
void write_text_file(const std::filesystem::path &path, const std::string &text);

}  // namespace lambert
