#pragma once
// Runs the built smarticles CLI (SMARTICLES_CLI) as a subprocess: arguments,
// stdin bytes, environment changes, stderr on a pipe or on a pseudo-terminal,
// a signal sent when stderr shows a given text, and a timeout. Returns the
// exit status (128 + N when killed by signal N), stdout, stderr and time.

#include <pty.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cerrno>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace smarticles::test {

struct CliRun {
    CliRun() = default;
    explicit CliRun(std::vector<std::string> arguments) : args(std::move(arguments)) {}

    std::vector<std::string> args;
    std::string stdin_data;
    /// Environment changes: (name, value) sets, (name, nullopt) removes.
    std::vector<std::pair<std::string, std::optional<std::string>>> env;
    bool stderr_on_terminal = false;  ///< stderr on a pseudo-terminal instead of a pipe
    std::string stdout_path;          ///< stdout to this file instead of a pipe (e.g. /dev/full)
    /// RLIMIT_FSIZE of the child (0: unchanged), with SIGXFSZ ignored: a
    /// write past it fails with EFBIG, as a full disk fails with ENOSPC.
    std::uint64_t file_size_limit = 0;
    /// Send `signals` (in order, `signal_gap_s` apart) once stderr contains `signal_when`.
    std::string signal_when;
    std::vector<int> signals;
    double signal_gap_s = 0.0;
    double timeout_s = 300.0;
};

struct CliResult {
    int status = -1;         ///< exit status, or 128 + signal number
    bool signalled = false;  ///< killed by a signal
    std::string out, err;
    double seconds = 0.0;          ///< start to exit
    double after_signal_s = -1.0;  ///< first signal to exit
};

inline CliResult run_cli(const CliRun& run) {
    using clock = std::chrono::steady_clock;
    int in[2], out[2], err[2];
    if (::pipe(in) != 0 || ::pipe(out) != 0) throw std::runtime_error("pipe");
    int pty_slave = -1;
    if (run.stderr_on_terminal) {
        if (::openpty(&err[0], &pty_slave, nullptr, nullptr, nullptr) != 0) throw std::runtime_error("openpty");
        err[1] = pty_slave;
    } else if (::pipe(err) != 0) {
        throw std::runtime_error("pipe");
    }
    std::vector<std::string> argv_s{SMARTICLES_CLI};
    argv_s.insert(argv_s.end(), run.args.begin(), run.args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);

    const auto t0 = clock::now();
    const pid_t pid = ::fork();
    if (pid < 0) throw std::runtime_error("fork");
    if (pid == 0) {
        ::dup2(in[0], 0);
        if (!run.stdout_path.empty()) {
            const int fd = ::open(run.stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
            ::dup2(fd, 1);
        } else {
            ::dup2(out[1], 1);
        }
        ::dup2(err[1], 2);
        for (int fd : {in[0], in[1], out[0], out[1], err[0], err[1]}) ::close(fd);
        for (const auto& [name, value] : run.env) {
            if (value) ::setenv(name.c_str(), value->c_str(), 1);
            else ::unsetenv(name.c_str());
        }
        ::signal(SIGPIPE, SIG_DFL);
        if (run.file_size_limit > 0) {
            ::signal(SIGXFSZ, SIG_IGN);
            const struct rlimit lim {run.file_size_limit, run.file_size_limit};
            ::setrlimit(RLIMIT_FSIZE, &lim);
        }
        ::execv(argv[0], argv.data());
        ::_exit(127);
    }
    ::close(in[0]);
    ::close(out[1]);
    ::close(err[1]);
    ::signal(SIGPIPE, SIG_IGN);  // the child may not read all of stdin
    // stdin: written by the poll loop, then closed.
    std::size_t in_done = 0;
    int in_fd = in[1];
    if (run.stdin_data.empty()) {
        ::close(in_fd);
        in_fd = -1;
    }
    CliResult r;
    bool out_open = true, err_open = true;
    std::size_t signals_sent = 0;
    clock::time_point first_signal{}, last_signal{};
    auto seconds_since = [](clock::time_point t) { return std::chrono::duration<double>(clock::now() - t).count(); };
    int status = 0;
    bool exited = false;
    while (!exited) {
        std::vector<pollfd> fds;
        if (out_open) fds.push_back({out[0], POLLIN, 0});
        if (err_open) fds.push_back({err[0], POLLIN, 0});
        if (in_fd >= 0) fds.push_back({in_fd, POLLOUT, 0});
        if (!fds.empty()) ::poll(fds.data(), fds.size(), 20);
        else ::usleep(20000);
        for (const pollfd& p : fds) {
            if (!(p.revents & (POLLIN | POLLHUP | POLLERR | POLLOUT))) continue;
            if (p.fd == in_fd) {
                const ssize_t n = ::write(in_fd, run.stdin_data.data() + in_done, run.stdin_data.size() - in_done);
                if (n > 0) in_done += static_cast<std::size_t>(n);
                if (n < 0 || in_done == run.stdin_data.size()) {
                    ::close(in_fd);
                    in_fd = -1;
                }
                continue;
            }
            char buf[65536];
            const ssize_t n = ::read(p.fd, buf, sizeof buf);
            std::string& dst = p.fd == out[0] ? r.out : r.err;
            if (n > 0) dst.append(buf, static_cast<std::size_t>(n));
            else if (n == 0 || (n < 0 && errno != EINTR && errno != EAGAIN)) {  // EIO: the pty's last writer left
                if (p.fd == out[0]) out_open = false;
                else err_open = false;
            }
        }
        if (signals_sent < run.signals.size() && !run.signal_when.empty() &&
            r.err.find(run.signal_when) != std::string::npos &&
            (signals_sent == 0 || seconds_since(last_signal) >= run.signal_gap_s)) {
            ::kill(pid, run.signals[signals_sent]);
            last_signal = clock::now();
            if (signals_sent == 0) first_signal = last_signal;
            ++signals_sent;
        }
        const pid_t w = ::waitpid(pid, &status, WNOHANG);
        if (w == pid) exited = true;
        else if (seconds_since(t0) > run.timeout_s) {
            ::kill(pid, SIGKILL);
            ::waitpid(pid, &status, 0);
            exited = true;
            r.err += "\n[test: killed after the timeout]";
        }
    }
    const auto t_exit = clock::now();
    // What is left in the pipes after the exit.
    for (int fd : {out[0], err[0]}) {
        if ((fd == out[0] && !out_open) || (fd == err[0] && !err_open)) continue;
        ::fcntl(fd, F_SETFL, O_NONBLOCK);
        char buf[65536];
        ssize_t n;
        while ((n = ::read(fd, buf, sizeof buf)) > 0) (fd == out[0] ? r.out : r.err).append(buf, static_cast<std::size_t>(n));
    }
    if (in_fd >= 0) ::close(in_fd);
    ::close(out[0]);
    ::close(err[0]);
    r.seconds = std::chrono::duration<double>(t_exit - t0).count();
    if (signals_sent > 0) r.after_signal_s = std::chrono::duration<double>(t_exit - first_signal).count();
    if (WIFEXITED(status)) r.status = WEXITSTATUS(status);
    else if (WIFSIGNALED(status)) {
        r.signalled = true;
        r.status = 128 + WTERMSIG(status);
    }
    return r;
}

}  // namespace smarticles::test
