// The output set, the temporaries' names and the registry a signal handler empties.
#include "engine/output/output_set.h"

#include <fmt/format.h>
#include <openssl/evp.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <sstream>

namespace apm {

namespace fs = std::filesystem;

// ---- The registry of live temporaries ----
//
// A fixed array, so that a signal handler can walk it without allocating. A slot is
// free (0), being written (1) or holds a path (2); `g_phase` is idle, committing or
// aborting, and whichever of commit() and the handler claims it first wins (compare
// and swap), so the handler never unlinks in the middle of the renames and nothing is
// registered after the handler started unlinking. All atomics are sequentially
// consistent: that ordering is what makes the claims exclusive.

namespace {

constexpr int kSlots = 64;
constexpr size_t kMaxPath = 4096;
enum Phase : int { kIdle, kCommitting, kAborting };

struct Slot {
    std::atomic<int> state{0};
    char path[kMaxPath];
};
Slot g_slots[kSlots];
std::atomic<int> g_phase{kIdle};

// The handler has claimed the process and is about to _exit: wait for it.
[[noreturn]] void wait_for_exit() {
    for (;;) ::pause();
}

// The slot now holding `path`, or -1 when every slot is taken or the path is too
// long (that temporary is then only found again by remove_stale_temporaries).
int register_temporary(const std::string& path) {
    if (path.size() >= kMaxPath) return -1;
    for (int i = 0; i < kSlots; ++i) {
        int free = 0;
        if (!g_slots[i].state.compare_exchange_strong(free, 1)) continue;
        if (g_phase.load() == kAborting) wait_for_exit();
        std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
        g_slots[i].state.store(2);
        return i;
    }
    return -1;
}

void unregister_temporary(int slot) {
    if (slot >= 0) g_slots[slot].state.store(0);
}

std::atomic<unsigned> g_temp_counter{0};

std::string name_prefix(const std::string& path) {
    return fmt::format(".{}.apm-tmp.", fs::path(path).filename().string());
}

}  // namespace

bool remove_registered_temporaries() noexcept {
    int idle = kIdle;
    if (!g_phase.compare_exchange_strong(idle, kAborting)) return false;
    for (Slot& s : g_slots)
        if (s.state.load() == 2) ::unlink(s.path);
    return true;
}

std::string temporary_name(const std::string& path) {
    const fs::path p(path);
    return (p.parent_path() / fmt::format("{}{}.{}", name_prefix(path),
                                          static_cast<long>(::getpid()),
                                          g_temp_counter++))
        .string();
}

// ---- AtomicFile (declared in writers.h) ----

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
    temp_ = temporary_name(path_);
    slot_ = register_temporary(temp_);
}

AtomicFile::~AtomicFile() {
    if (!committed_) std::remove(temp_.c_str());  // may not exist: nothing to do then
    unregister_temporary(slot_);
}

void AtomicFile::commit() {
    if (committed_) return;
    // rename() within one folder replaces the destination atomically (POSIX).
    if (std::rename(temp_.c_str(), path_.c_str()) != 0)
        throw OutputError(
            fmt::format("cannot write {}: {}", path_, std::strerror(errno)));
    committed_ = true;
    unregister_temporary(slot_);
    slot_ = -1;
}

// ---- Stale temporaries ----

namespace {

bool process_alive(long pid) {
    return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

// When process `pid` started (seconds since the epoch), from /proc; nullopt where
// /proc does not tell.
std::optional<double> process_start(long pid) {
    std::ifstream stat(fmt::format("/proc/{}/stat", pid));
    std::string text((std::istreambuf_iterator<char>(stat)), {});
    const size_t comm_end = text.rfind(')');  // the command name may hold spaces
    if (comm_end == std::string::npos) return std::nullopt;
    std::istringstream fields(text.substr(comm_end + 2));
    std::string field;
    // starttime is field 22; fields(3) starts at field 3.
    for (int i = 3; i <= 22 && fields >> field; ++i) {
    }
    long long ticks = 0;
    if (!fields || std::from_chars(field.data(), field.data() + field.size(), ticks).ec !=
                       std::errc())
        return std::nullopt;
    std::ifstream proc_stat("/proc/stat");
    for (std::string key; proc_stat >> key;) {
        if (key != "btime") continue;
        double boot = 0;
        if (!(proc_stat >> boot)) return std::nullopt;
        return boot +
               static_cast<double>(ticks) / static_cast<double>(::sysconf(_SC_CLK_TCK));
    }
    return std::nullopt;
}

// The PID in a temporary's name after `prefix` (".NAME.apm-tmp."), if it has the form.
std::optional<long> temporary_pid(const std::string& name, const std::string& prefix) {
    if (!name.starts_with(prefix)) return std::nullopt;
    const char* first = name.data() + prefix.size();
    const char* last = name.data() + name.size();
    long pid = 0;
    unsigned n = 0;
    auto a = std::from_chars(first, last, pid);
    if (a.ec != std::errc() || a.ptr == last || *a.ptr != '.' || pid <= 0)
        return std::nullopt;
    auto b = std::from_chars(a.ptr + 1, last, n);
    if (b.ec != std::errc() || b.ptr != last) return std::nullopt;
    return pid;
}

}  // namespace

int remove_stale_temporaries(const std::string& path) {
    fs::path folder = fs::path(path).parent_path();
    if (folder.empty()) folder = ".";
    const std::string prefix = name_prefix(path);
    std::error_code ec;
    int removed = 0;
    for (const auto& e : fs::directory_iterator(folder, ec)) {
        const std::string name = e.path().filename().string();
        const std::optional<long> pid = temporary_pid(name, prefix);
        if (!pid) continue;
        struct stat st {};
        if (::lstat(e.path().c_str(), &st) != 0 || !S_ISREG(st.st_mode)) continue;
        bool stale = !process_alive(*pid);
        if (!stale) {
            // A process cannot have written a file before it started: the PID is
            // another process's now. One second of slack for the clocks' rounding.
            const std::optional<double> start = process_start(*pid);
            stale = start && static_cast<double>(st.st_mtime) < *start - 1.0;
        }
        if (stale && ::unlink(e.path().c_str()) == 0) ++removed;
    }
    return removed;
}

// ---- The set ----

OutputSet::~OutputSet() = default;  // each uncommitted AtomicFile removes its own

AtomicFile& OutputSet::add(const std::string& path) {
    std::error_code ec;
    for (const auto& f : files_)
        if (fs::weakly_canonical(f->path(), ec) == fs::weakly_canonical(path, ec))
            throw OutputError(fmt::format("cannot write {}: named twice", path));
    files_.push_back(std::make_unique<AtomicFile>(path));
    return *files_.back();
}

nlohmann::json OutputSet::manifest(const std::string& folder) const {
    nlohmann::json m = nlohmann::json::object();
    const fs::path base = fs::absolute(folder.empty() ? "." : folder);
    for (const auto& f : files_) {
        std::error_code ec;
        const uintmax_t bytes = fs::file_size(f->temp_path(), ec);
        if (ec) continue;  // not written (yet)
        const std::string name =
            fs::absolute(f->path()).lexically_normal().lexically_relative(base).string();
        m[name] = {{"sha256", sha256_file(f->temp_path())}, {"bytes", bytes}};
    }
    return m;
}

void OutputSet::commit() {
    int idle = kIdle;
    if (!g_phase.compare_exchange_strong(idle, kCommitting)) wait_for_exit();
    struct Done {
        ~Done() { g_phase.store(kIdle); }
    } done;
    for (auto& f : files_) f->commit();
}

std::vector<std::string> mismatched_outputs(const nlohmann::json& stats,
                                            const std::string& stats_path) {
    std::vector<std::string> out;
    auto it = stats.find("outputs");
    if (it == stats.end() || !it->is_object()) return out;
    const fs::path folder = fs::path(stats_path).parent_path();
    for (const auto& [name, entry] : it->items()) {
        const fs::path file = folder / name;
        std::error_code ec;
        if (!fs::is_regular_file(file, ec) || !entry.is_object() ||
            !entry.contains("sha256"))
            continue;
        if (entry["sha256"] != sha256_file(file.string())) out.push_back(file.string());
    }
    return out;
}

// ---- SHA-256 ----

std::string sha256_file(const std::string& path) {
    auto fail = [&](const std::string& why) {
        return OutputError(fmt::format("cannot hash {}: {}", path, why));
    };
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"),
                                                      std::fclose);
    if (!f) throw fail(std::strerror(errno));
    std::unique_ptr<EVP_MD_CTX, void (*)(EVP_MD_CTX*)> ctx(EVP_MD_CTX_new(),
                                                           EVP_MD_CTX_free);
    if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1)
        throw fail("OpenSSL cannot start SHA-256");
    std::vector<unsigned char> buf(1 << 16);
    for (size_t n; (n = std::fread(buf.data(), 1, buf.size(), f.get())) > 0;)
        if (EVP_DigestUpdate(ctx.get(), buf.data(), n) != 1) throw fail("OpenSSL failed");
    if (std::ferror(f.get())) throw fail("read error");
    unsigned char digest[EVP_MAX_MD_SIZE];
    unsigned int len = 0;
    if (EVP_DigestFinal_ex(ctx.get(), digest, &len) != 1) throw fail("OpenSSL failed");
    std::string hex;
    for (unsigned i = 0; i < len; ++i) hex += fmt::format("{:02x}", digest[i]);
    return hex;
}

}  // namespace apm
