// All the files of one render as one set (docs/OUTPUTS.md, "Writing is atomic"): each
// is written to a temporary beside its destination, and only when every one is
// written are they renamed onto their names. A failure or a signal before that leaves
// the previous set whole and, once the temporaries are removed, no trace.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "engine/output/writers.h"

namespace apm {

class OutputSet {
  public:
    OutputSet() = default;
    ~OutputSet();  // removes the temporaries unless committed
    OutputSet(const OutputSet&) = delete;
    OutputSet& operator=(const OutputSet&) = delete;

    // A new member of the set, to be written through its temporary (the writers of
    // writers.h that take an AtomicFile). Throws OutputError if `path` is in the set.
    AtomicFile& add(const std::string& path);
    // Every member written so far (members whose temporary does not exist yet are
    // left out): path relative to `folder` -> {"sha256", "bytes"} of its temporary,
    // for the stats' "outputs" (the viewer's mixed-set check).
    nlohmann::json manifest(const std::string& folder) const;
    // Renames every temporary onto its name, in the order added. While it runs,
    // remove_registered_temporaries refuses, so this process's own signal handling
    // never cuts a set in the middle (a rename can still fail: then the set is mixed,
    // which the manifest shows).
    void commit();

  private:
    std::vector<std::unique_ptr<AtomicFile>> files_;
};

// The files named in the "outputs" of the stats at `stats_path` (manifest) whose bytes
// now differ from the recorded ones: a mixed set (one file from another render), or
// a file changed since. Files absent now are not listed.
std::vector<std::string> mismatched_outputs(const nlohmann::json& stats,
                                            const std::string& stats_path);

// SHA-256 of a file's bytes as 64 lower-case hex digits (OpenSSL); throws OutputError.
std::string sha256_file(const std::string& path);

// The temporary names of `path`: ".NAME.apm-tmp.PID.N" in the same folder, hidden and
// recognisable, so that stale ones (a render killed with SIGKILL) can be found again.
std::string temporary_name(const std::string& path);

// Removes the temporaries of `path` left by a process that no longer runs: a PID that
// is not alive, or alive but started after the temporary was last written (the PID
// was reused). A running render's temporaries are left alone. Returns the number
// removed.
int remove_stale_temporaries(const std::string& path);

// ---- For a signal handler (async-signal-safe, so any handler may call it) ----

// Unlinks every temporary of this process not yet renamed (AtomicFile registers its
// own); returns false, removing nothing, while an OutputSet is committing.
bool remove_registered_temporaries() noexcept;

}  // namespace apm
