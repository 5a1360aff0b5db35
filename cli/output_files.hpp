#pragma once
// The files a run writes, checked before the work and written only when the
// whole run succeeded, so that a failed or interrupted run leaves every
// previous file as it was (docs/cli.md, "Outputs").
//
// Before the work (add): a file's directory exists and takes new files (a
// temporary file is created there and removed again), the file is not a
// directory, not the input model (std::filesystem::equivalent) and not
// another output; at most one output is "-" (stdout).
//
// After the work (commit): every file is written to a temporary file in its
// target's directory (".NAME.XXXXXX.EXT"), fsync'd and closed with every
// error checked; then stdout and devices (e.g. /dev/null, /dev/full) are
// written; only when all of that succeeded are the temporary files renamed
// over their targets (rename(2) is atomic within a directory). Any error
// removes the temporary files and leaves the targets untouched; so does a
// signal that ends the process meanwhile (each temporary file is listed in
// TemporaryFiles, cli/interrupt.hpp, from before it is created until it is
// removed or renamed, and the probes and writes run under a CleanupScope).

#include <sys/types.h>

#include <functional>
#include <string>
#include <vector>

namespace smarticles::cli {

class OutputFiles {
public:
    /// Writes an output's bytes to the file at `path` (a temporary file with
    /// the target's extension); for writers that take a path.
    using PathWriter = std::function<void(const std::string& path)>;

    /// @brief Plans an output and checks it now, before the work.
    /// @param flag the option that names it, for messages ("-o", "--png")
    /// @param path the file, or "-" for stdout
    /// @param input the model's path ("-": stdin), which no output may replace
    /// @param extensions the file name extensions a regular file may have
    /// (".svg"; "" for any); stdout and devices take any format
    /// @return the output's index
    /// @throw InputError naming the flag, the path and what is wrong
    std::size_t add(const std::string& flag, const std::string& path, const std::string& input,
                    const std::vector<std::string>& extensions = {});

    /// The output's content: bytes, or a writer that writes a file by path
    /// (files only, not stdout or devices).
    void set(std::size_t index, std::string bytes);
    void set(std::size_t index, PathWriter writer);

    /// @brief Writes every output as the header says.
    /// @throw OutputError naming the file and the system's reason (e.g. "No
    /// space left on device"); the targets are then as they were before.
    void commit();

    [[nodiscard]] std::size_t size() const { return outputs_.size(); }
    [[nodiscard]] const std::string& path(std::size_t index) const { return outputs_[index].path; }

private:
    enum class Kind { standard_output, file, device };
    struct Output {
        std::string flag, path;  // as the user wrote them
        Kind kind = Kind::file;
        std::string target;  // the file to replace (symbolic links resolved)
        std::string directory;
        mode_t mode = 0644;  // of the new file: the old file's, or 0666 & ~umask
        std::string bytes;
        PathWriter writer;
    };
    std::vector<Output> outputs_;
};

}  // namespace smarticles::cli
