// Files for tests: a private temporary folder, and a file's bytes.
#pragma once

#include <gtest/gtest.h>
#include <sys/mount.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace apm::test {

// A fresh folder under the system temp dir, removed with the object. Its name carries
// the process id (ctest runs one binary's tests in parallel processes) and, unless
// given, the running test's suite and name.
class TempDir {
  public:
    TempDir() : TempDir(current_test_name()) {}
    explicit TempDir(const std::string& name)
        : path_(std::filesystem::temp_directory_path() /
                ("apm_test_" + name + "_" + std::to_string(::getpid()))) {
        std::filesystem::remove_all(path_);
        std::filesystem::create_directories(path_);
    }
    ~TempDir() { std::filesystem::remove_all(path_); }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;

    const std::filesystem::path& path() const { return path_; }
    std::string str() const { return path_.string(); }
    std::string file(const std::string& name) const { return (path_ / name).string(); }
    // Writes `text` to `name` (folders created as needed); returns the file's path.
    std::string write(const std::string& name, const std::string& text) const {
        std::filesystem::path p = path_ / name;
        std::filesystem::create_directories(p.parent_path());
        std::ofstream(p, std::ios::binary) << text;
        return p.string();
    }
    // Every entry of the folder (to prove that no temporary was left behind).
    std::set<std::string> entries() const {
        std::set<std::string> out;
        for (const auto& e : std::filesystem::directory_iterator(path_))
            out.insert(e.path().filename());
        return out;
    }

  private:
    static std::string current_test_name() {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        if (!info) return "outside_a_test";
        std::string name = std::string(info->test_suite_name()) + "_" + info->name();
        std::replace(name.begin(), name.end(), '/', '_');  // parameterised tests
        return name;
    }

    std::filesystem::path path_;
};

// A TempDir with a tmpfs of `bytes` mounted on it, for full-disk tests; mounted() is
// false where this process may not mount (not root, or no CAP_SYS_ADMIN).
class SmallFileSystem {
  public:
    explicit SmallFileSystem(size_t bytes) {
        const std::string options = "size=" + std::to_string(bytes);
        mounted_ = ::mount("tmpfs", dir_.str().c_str(), "tmpfs", 0, options.c_str()) == 0;
    }
    ~SmallFileSystem() {
        if (mounted_) ::umount(dir_.str().c_str());
    }
    SmallFileSystem(const SmallFileSystem&) = delete;
    SmallFileSystem& operator=(const SmallFileSystem&) = delete;
    bool mounted() const { return mounted_; }
    const TempDir& dir() const { return dir_; }

  private:
    TempDir dir_;
    bool mounted_ = false;
};

inline std::string read_file(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

}  // namespace apm::test
