// Input files: bounded size, regular files only, never a blocking open.

#include "engine/scene/input_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

#include "engine/scene/scene.h"

namespace apm {

namespace {
thread_local InputFileLog* active_log = nullptr;
}  // namespace

InputFileLog::InputFileLog() : outer_(active_log) { active_log = this; }
InputFileLog::~InputFileLog() { active_log = outer_; }

FileRead read_input_file(const std::filesystem::path& path) {
    if (active_log) {
        std::error_code ec;
        active_log->files.push_back(std::filesystem::absolute(path, ec).string());
    }
    const auto failed = [] {
        return fmt::format("cannot be read: {}", std::strerror(errno));
    };
    const std::string not_regular = "is not a regular file (a FIFO, device or socket)";
    const std::string too_big =
        fmt::format("is larger than the limit of {} GiB", kMaxInputFileBytes >> 30);
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0)
        return {{}, errno == ENOENT ? "not found" : failed()};
    if (S_ISDIR(st.st_mode)) return {{}, "is a folder"};
    // A FIFO would block the read forever, a device such as /dev/zero never end.
    if (!S_ISREG(st.st_mode)) return {{}, not_regular};
    if (uint64_t(st.st_size) > kMaxInputFileBytes) return {{}, too_big};
    // O_NONBLOCK: should the path have become a FIFO since stat(), open() must not wait
    // for a writer; fstat() then refuses it.
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return {{}, failed()};
    struct Closer {
        int fd;
        ~Closer() { ::close(fd); }
    } closer{fd};
    if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) return {{}, not_regular};
    std::string text;
    text.reserve(size_t(st.st_size));
    char buf[1 << 16];
    while (true) {
        const ssize_t n = ::read(fd, buf, sizeof buf);
        if (n < 0 && errno == EINTR) continue;
        if (n < 0) return {{}, failed()};
        if (n == 0) return {std::move(text), {}};
        if (text.size() + size_t(n) > kMaxInputFileBytes)
            return {{}, too_big};  // it grew
        text.append(buf, size_t(n));
    }
}

}  // namespace apm
