// Running a program as a test would from a shell: the exit code, stdout and stderr.
#pragma once

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <string>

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
