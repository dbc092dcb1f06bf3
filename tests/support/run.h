// Running a program as a test would from a shell: the exit code, stdout and stderr.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <thread>

#include "tests/support/files.h"

namespace apm::test {

struct CommandResult {
    int code = -1;  // the exit code; -1 when the command did not exit normally
    std::string out, err;
};

// Runs `command` under /bin/sh with stdout and stderr captured (a redirection inside
// `command`, such as 2>/dev/null, still applies to it).
inline CommandResult run(const std::string& command) {
    static std::atomic<int> count{0};
    TempDir dir("run" + std::to_string(count++));
    const std::string shell =
        "{ " + command + "\n} >'" + dir.file("out") + "' 2>'" + dir.file("err") + "'";
    const int status = std::system(shell.c_str());
    CommandResult r;
    r.code = status != -1 && WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    r.out = read_file(dir.file("out"));
    r.err = read_file(dir.file("err"));
    return r;
}

// `command` running in the background (the shell exec's it, so a signal sent to pid()
// reaches the command itself), its output captured as run() does.
class Background {
  public:
    explicit Background(const std::string& command) {
        static std::atomic<int> count{0};
        dir_ = std::make_unique<TempDir>("bg" + std::to_string(count++));
        const std::string shell = "exec " + command + " >'" + dir_->file("out") +
                                  "' 2>'" + dir_->file("err") + "'";
        pid_ = ::fork();
        if (pid_ == 0) {
            ::execl("/bin/sh", "sh", "-c", shell.c_str(), static_cast<char*>(nullptr));
            ::_exit(127);
        }
    }
    ~Background() {
        if (pid_ > 0 && !done_) {
            ::kill(pid_, SIGKILL);
            ::waitpid(pid_, nullptr, 0);
        }
    }
    Background(const Background&) = delete;
    Background& operator=(const Background&) = delete;

    pid_t pid() const { return pid_; }
    void signal(int sig) const { ::kill(pid_, sig); }
    // Waits (up to `timeout`) until the process blocks `sig` in its main thread, which
    // the engine does when it takes signals on a thread of its own: a signal sent
    // before that would kill it by default disposition, which on a loaded machine a
    // fixed sleep cannot rule out. Reads SigBlk of /proc/PID/status (Linux).
    bool wait_until_blocked(int sig, std::chrono::seconds timeout) const {
        const auto end = std::chrono::steady_clock::now() + timeout;
        const std::string status = "/proc/" + std::to_string(pid_) + "/status";
        while (std::chrono::steady_clock::now() < end) {
            std::ifstream in(status);
            std::string line;
            while (std::getline(in, line))
                if (line.rfind("SigBlk:", 0) == 0 &&
                    (std::stoull(line.substr(7), nullptr, 16) >> (sig - 1)) & 1)
                    return true;
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        return false;
    }
    // Waits for the exit; code is -1 when the command was killed by a signal.
    CommandResult wait() {
        int status = 0;
        ::waitpid(pid_, &status, 0);
        done_ = true;
        CommandResult r;
        r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        r.out = read_file(dir_->file("out"));
        r.err = read_file(dir_->file("err"));
        return r;
    }

  private:
    std::unique_ptr<TempDir> dir_;
    pid_t pid_ = -1;
    bool done_ = false;
};

// apm-engine (APM_ENGINE_EXE, set by the build) with `args`, as a shell command.
inline std::string engine_command(const std::string& args) {
    return std::string("'") + APM_ENGINE_EXE + "' " + args;
}

}  // namespace apm::test
