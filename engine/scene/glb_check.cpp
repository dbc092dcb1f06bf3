#include "engine/scene/glb_check.h"

#include <fmt/format.h>

#include <cstdint>

#include "engine/scene/scene.h"

namespace apm {
namespace {

// A little-endian uint32 at `at` (the caller checked that 4 bytes are there).
uint64_t u32(std::string_view b, size_t at) {
    uint64_t v = 0;
    for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(b[at + i]);
    return v;
}

}  // namespace

void check_glb_container(std::string_view bytes, const std::string& origin) {
    constexpr size_t kHeader = 12, kChunkHeader = 8;
    if (bytes.size() < kHeader)
        throw SceneError(fmt::format(
            "{}: a GLB file of {} bytes, shorter than its header", origin, bytes.size()));
    const uint64_t version = u32(bytes, 4), length = u32(bytes, 8);
    if (length > bytes.size())
        throw SceneError(
            fmt::format("{}: the GLB header declares {} bytes, the file has {}", origin,
                        length, bytes.size()));
    if (version == 1) {  // KHR_binary_glTF: content length and format after the header
        if (length < kHeader + 8) return;  // Assimp refuses it
        const uint64_t content = u32(bytes, kHeader);
        if (content > length - kHeader - 8)
            throw SceneError(
                fmt::format("{}: the GLB content declares {} bytes, more than the {} "
                            "after the header",
                            origin, content, length - kHeader - 8));
        return;
    }
    for (size_t at = kHeader; at + kChunkHeader <= length;) {
        const uint64_t chunk = u32(bytes, at);
        const uint64_t left = length - at - kChunkHeader;
        if (chunk > left)
            throw SceneError(fmt::format(
                "{}: a GLB chunk at byte {} declares {} bytes, more than the {} after it",
                origin, at, chunk, left));
        at += kChunkHeader + static_cast<size_t>(chunk);
    }
}

}  // namespace apm
