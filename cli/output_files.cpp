#include "cli/output_files.hpp"

#include "cli/commands.hpp"
#include "cli/interrupt.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <random>
#include <system_error>

namespace smarticles::cli {

namespace fs = std::filesystem;

namespace {

std::string reason(int err) { return std::strerror(err); }


// Six random characters for a temporary file's name, as mkstemp(3) makes them.
std::string random_suffix() {
    static constexpr char kChars[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789";
    static std::mt19937_64 rng(std::random_device{}() ^ (static_cast<std::uint64_t>(::getpid()) << 32) ^
                               static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()));
    std::string s(6, ' ');
    for (char& c : s) c = kChars[rng() % (sizeof kChars - 1)];
    return s;
}

// A temporary file next to a target (".NAME.XXXXXX.EXT"); removed unless
// released. Its path is listed in TemporaryFiles before the file is created
// and until it is removed or renamed, so that a signal ending the process
// removes it (cli/interrupt.hpp).
class TempFile {
public:
    TempFile() = default;
    TempFile(const std::string& directory, const std::string& target) {
        const fs::path t(target);
        const std::string ext = t.extension().string();
        for (int attempt = 0; attempt < 100; ++attempt) {
            std::string name =
                (fs::path(directory) / ("." + t.filename().string() + "." + random_suffix() + ext)).string();
            entry_ = TemporaryFiles::add(name);
            fd_ = ::open(name.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0600);
            if (fd_ >= 0) {
                path_ = std::move(name);
                return;
            }
            error_ = errno;
            TemporaryFiles::drop(entry_);
            entry_ = -1;
            if (error_ != EEXIST) return;
        }
    }
    TempFile(TempFile&& o) noexcept : fd_(o.fd_), error_(o.error_), entry_(o.entry_), path_(std::move(o.path_)) {
        o.fd_ = -1;
        o.entry_ = -1;
        o.path_.clear();
    }
    TempFile& operator=(TempFile&& o) noexcept {
        if (this != &o) {
            this->~TempFile();
            fd_ = o.fd_;
            error_ = o.error_;
            entry_ = o.entry_;
            path_ = std::move(o.path_);
            o.fd_ = -1;
            o.entry_ = -1;
            o.path_.clear();
        }
        return *this;
    }
    ~TempFile() {
        if (fd_ >= 0) ::close(fd_);
        if (!path_.empty()) ::unlink(path_.c_str());
        TemporaryFiles::drop(entry_);
    }
    [[nodiscard]] int fd() const { return fd_; }
    [[nodiscard]] int error() const { return error_; }
    [[nodiscard]] const std::string& path() const { return path_; }
    /// Closes the descriptor; returns errno or 0.
    int close() {
        const int r = ::close(fd_);
        fd_ = -1;
        return r == 0 ? 0 : errno;
    }
    /// After a successful rename: nothing left to remove.
    void release() {
        path_.clear();
        TemporaryFiles::drop(entry_);
        entry_ = -1;
    }

private:
    int fd_ = -1;
    int error_ = 0;
    int entry_ = -1;
    std::string path_;
};

// write(2) until done; returns errno or 0.
int write_all(int fd, const std::string& bytes) {
    const char* p = bytes.data();
    std::size_t left = bytes.size();
    while (left > 0) {
        const ssize_t n = ::write(fd, p, left);
        if (n < 0) {
            if (errno == EINTR) continue;
            return errno;
        }
        if (n == 0) return EIO;
        p += n;
        left -= static_cast<std::size_t>(n);
    }
    return 0;
}

// fsync when the descriptor is a regular file (a pipe or a terminal has
// nothing to sync and says EINVAL); returns errno or 0.
int sync_if_file(int fd) {
    struct stat st {};
    if (::fstat(fd, &st) != 0) return errno;
    if (!S_ISREG(st.st_mode)) return 0;
    return ::fsync(fd) == 0 ? 0 : errno;
}

mode_t default_mode() {
    const mode_t mask = ::umask(0);
    ::umask(mask);
    return 0666 & ~mask;
}

}  // namespace

std::size_t OutputFiles::add(const std::string& flag, const std::string& path, const std::string& input,
                             const std::vector<std::string>& extensions) {
    Output o;
    o.flag = flag;
    o.path = path;
    auto fail = [&](const std::string& what) { throw InputError(flag + " " + path + ": " + what); };
    if (path.empty()) fail("expected a file name or - (stdout)");
    if (path == "-") {
        for (const Output& other : outputs_)
            if (other.kind == Kind::standard_output)
                fail("stdout is already taken by " + other.flag + " -; at most one output may be -");
        o.kind = Kind::standard_output;
        outputs_.push_back(std::move(o));
        return outputs_.size() - 1;
    }

    std::error_code ec;
    const fs::path p(path);
    const fs::file_status st = fs::status(p, ec);  // follows symbolic links
    if (fs::exists(st)) {
        if (fs::is_directory(st)) fail("is a directory, expected a file name");
        if (input != "-" && fs::equivalent(p, fs::path(input), ec) && !ec)
            fail("is the input model; writing it would destroy the model");
        if (::access(path.c_str(), W_OK) != 0) fail("not writable: " + reason(errno));
        if (fs::is_regular_file(st)) {
            o.target = fs::canonical(p, ec).string();
            if (ec) fail("cannot resolve the path: " + ec.message());
            struct stat sb {};
            if (::stat(o.target.c_str(), &sb) != 0) fail(reason(errno));
            o.mode = sb.st_mode & 07777;
            o.kind = Kind::file;
            o.directory = fs::path(o.target).parent_path().string();
        } else {
            // /dev/null, /dev/full, /dev/stdout, a named pipe: written in
            // place, never replaced (and not resolved: /dev/stdout may lead
            // to "pipe:[...]").
            o.target = path;
            o.kind = Kind::device;
        }
    } else {
        if (fs::is_symlink(fs::symlink_status(p, ec))) fail("is a symbolic link to a file that does not exist");
        const fs::path absolute = fs::absolute(p, ec).lexically_normal();
        if (ec || absolute.filename().empty()) fail("expected a file name");
        const fs::path dir = absolute.parent_path();
        if (!fs::is_directory(dir, ec))
            fail("the directory " + dir.string() + (fs::exists(dir, ec) ? " is not a directory" : " does not exist"));
        o.target = (fs::canonical(dir, ec) / absolute.filename()).string();
        if (ec) fail("cannot resolve the directory: " + ec.message());
        o.directory = fs::path(o.target).parent_path().string();
        o.mode = default_mode();
        o.kind = Kind::file;
    }
    if (o.kind == Kind::file && !extensions.empty()) {
        const std::string ext = fs::path(path).extension().string();
        bool ok = false;
        std::string names;
        for (const std::string& e : extensions) {
            ok = ok || ext == e;
            names += (names.empty() ? "" : " or ") + e;
        }
        if (!ok) fail("expected a " + names + " file name (or - for stdout)");
    }
    if (o.kind == Kind::file) {
        // The proof that the directory takes new files (permissions, a
        // read-only file system, no inodes left): make one and remove it.
        const CleanupScope signals;
        const TempFile probe(o.directory, o.target);
        if (probe.fd() < 0)
            fail("cannot create files in the directory " + o.directory + ": " + reason(probe.error()));
    }
    for (const Output& other : outputs_) {
        if (other.kind == Kind::standard_output) continue;
        if (other.target == o.target || (fs::equivalent(other.path, path, ec) && !ec))
            fail("names the same file as " + other.flag + " " + other.path);
    }
    outputs_.push_back(std::move(o));
    return outputs_.size() - 1;
}

void OutputFiles::set(std::size_t index, std::string bytes) { outputs_.at(index).bytes = std::move(bytes); }

void OutputFiles::set(std::size_t index, PathWriter writer) {
    Output& o = outputs_.at(index);
    if (o.kind != Kind::file)
        throw InputError(o.flag + " " + o.path + ": this output can only be written to a regular file");
    o.writer = std::move(writer);
}

void OutputFiles::commit() {
    bool files = false;
    for (const Output& o : outputs_) files = files || o.kind == Kind::file;
    auto fail = [files](const Output& o, const std::string& what) {
        throw OutputError(o.flag + " " + o.path + ": " + what + (files ? "; no file was changed" : ""));
    };
    // A signal now removes the temporary files before the process ends
    // (a second one, under a render's InterruptScope).
    const CleanupScope signals;
    // 1. Every file to a temporary file next to it, synced and closed.
    std::vector<TempFile> temps(outputs_.size());
    for (std::size_t i = 0; i < outputs_.size(); ++i) {
        const Output& o = outputs_[i];
        if (o.kind != Kind::file) continue;
        TempFile t(o.directory, o.target);
        if (t.fd() < 0) fail(o, "cannot create a temporary file in " + o.directory + ": " + reason(t.error()));
        if (o.writer) {
            try {
                o.writer(t.path());
            } catch (const std::exception& e) {
                fail(o, e.what());
            }
        } else if (const int err = write_all(t.fd(), o.bytes)) {
            fail(o, "write failed: " + reason(err));
        }
        if (::fchmod(t.fd(), o.mode) != 0) fail(o, "cannot set the file's mode: " + reason(errno));
        if (::fsync(t.fd()) != 0) fail(o, "write failed: " + reason(errno));
        if (const int err = t.close()) fail(o, "write failed: " + reason(err));
        temps[i] = std::move(t);
    }
    // 2. stdout and devices, in place.
    for (const Output& o : outputs_) {
        if (o.kind == Kind::standard_output) {
            if (const int err = write_all(STDOUT_FILENO, o.bytes)) fail(o, "write to stdout failed: " + reason(err));
            if (const int err = sync_if_file(STDOUT_FILENO)) fail(o, "write to stdout failed: " + reason(err));
        } else if (o.kind == Kind::device) {
            const int fd = ::open(o.target.c_str(), O_WRONLY | O_CLOEXEC);
            if (fd < 0) fail(o, "cannot open for writing: " + reason(errno));
            int err = write_all(fd, o.bytes);
            if (::close(fd) != 0 && err == 0) err = errno;
            if (err) fail(o, "write failed: " + reason(err));
        }
    }
    // 3. Everything is written: the temporary files replace their targets.
    for (std::size_t i = 0; i < outputs_.size(); ++i) {
        if (temps[i].path().empty()) continue;
        const Output& o = outputs_[i];
        if (::rename(temps[i].path().c_str(), o.target.c_str()) != 0)
            throw OutputError(o.flag + " " + o.path + ": cannot replace the file: " + reason(errno));
        temps[i].release();
        // The rename itself on disk (best effort: some file systems refuse
        // to sync a directory).
        const int dir = ::open(o.directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
        if (dir >= 0) {
            ::fsync(dir);
            ::close(dir);
        }
    }
}

}  // namespace smarticles::cli
