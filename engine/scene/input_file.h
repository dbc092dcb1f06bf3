// Reading the user's files (scene files, mesh files and the files a mesh refers to) with
// the limits of docs/SCENE_FORMAT.md, "Limits".
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace apm {

// The bytes of a regular file of at most kMaxInputFileBytes, or, in `problem`, why not: a
// phrase that follows the file's name ("not found", "is a folder", ...).
struct FileRead {
    std::string text, problem;
};

FileRead read_input_file(const std::filesystem::path& path);

// While one lives, the absolute paths of the files read_input_file reads on this thread
// (a scene file and its meshes: what apm.distributed ships to its workers).
class InputFileLog {
  public:
    InputFileLog();
    ~InputFileLog();
    InputFileLog(const InputFileLog&) = delete;
    InputFileLog& operator=(const InputFileLog&) = delete;
    std::vector<std::string> files;

  private:
    InputFileLog* outer_;
};

}  // namespace apm
