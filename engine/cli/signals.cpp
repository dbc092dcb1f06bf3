#include "engine/cli/signals.h"

#include <signal.h>
#include <unistd.h>

#include <atomic>

#include "engine/output/output_set.h"
#include "engine/render/cancel.h"

namespace apm::cli {

namespace {

std::atomic<int> g_signal{0};
static_assert(std::atomic<int>::is_always_lock_free, "used in a signal handler");

// Runs on whichever thread the kernel picks (TBB's and PoCL's included): only
// async-signal-safe calls.
void on_signal(int sig) {
    int none = 0;
    if (g_signal.compare_exchange_strong(none, sig)) return;  // the first: stop softly
    // The second: at once, unless the renames of a finished set are under way (they
    // take microseconds and make the new set whole; the render then ends normally).
    if (remove_registered_temporaries()) ::_exit(128 + sig);
}

}  // namespace

void install_signal_handlers() {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;  // a blocking read or write resumes; the flag is polled
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

int received_signal() { return g_signal.load(); }

void throw_if_interrupted() {
    if (received_signal() != 0) throw Interrupted();
}

int interrupted_exit_code() { return 128 + received_signal(); }

}  // namespace apm::cli
