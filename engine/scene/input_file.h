// Reading the user's files (scene files, mesh files and the files a mesh refers to) with
// the limits of docs/SCENE_FORMAT.md, "Limits".
#pragma once

#include <filesystem>
#include <string>

namespace apm {

// The bytes of a regular file of at most kMaxInputFileBytes, or, in `problem`, why not: a
// phrase that follows the file's name ("not found", "is a folder", ...).
struct FileRead {
    std::string text, problem;
};

FileRead read_input_file(const std::filesystem::path& path);

}  // namespace apm
