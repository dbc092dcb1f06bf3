// The signals are taken by sigwait on a thread of their own, blocked in every other
// thread: LLVM inside PoCL installs SIGINT/SIGTERM handlers while it compiles a kernel
// (they delete its temporaries and re-raise), and a signal delivered to those failed
// the kernel build or killed the process by default disposition in the signal trials.
#include "engine/cli/signals.h"

#include <pthread.h>
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include "engine/output/output_set.h"
#include "engine/render/cancel.h"

namespace apm::cli {

namespace {

std::atomic<int> g_signal{0};

void on_signal(int sig) {
    int none = 0;
    if (g_signal.compare_exchange_strong(none, sig)) return;  // the first: stop softly
    // The second: at once, unless the renames of a finished set are under way (they
    // take microseconds and make the new set whole; the render then ends normally).
    if (remove_registered_temporaries()) ::_exit(128 + sig);
}

}  // namespace

void install_signal_handlers() {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    // Threads inherit the mask: this runs before the first (OpenCL, TBB) is started.
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    std::thread([set] {
        for (int sig = 0;;)
            if (sigwait(&set, &sig) == 0) on_signal(sig);
    }).detach();
}

int received_signal() { return g_signal.load(); }

void throw_if_interrupted() {
    if (received_signal() != 0) throw Interrupted();
}

int interrupted_exit_code() { return 128 + received_signal(); }

}  // namespace apm::cli
