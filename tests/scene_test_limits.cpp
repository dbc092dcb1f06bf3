// engine/scene: the input limits (docs/SCENE_FORMAT.md, "Limits") and the bad inputs of
// docs/RELIABILITY.md: huge or non-finite coordinates, bad OBJ data, several YAML
// documents, deep nesting, long values, and scene or mesh paths that are no regular file.
// Also replays the fuzz corpus (tests/fuzz/corpus/) through the loader.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <future>
#include <random>
#include <string>
#include <vector>

#include "engine/scene/mesh_import.h"
#include "engine/scene/scene.h"
#include "tests/support/files.h"

namespace fs = std::filesystem;
using apm::SceneError;
using apm::test::TempDir;

namespace {

const std::string kSource = APM_SOURCE_DIR;

// A valid scene with one line left for a shape or light: `{shape}` and `{light}` stand
// for the entries under test.
std::string scene(const std::string& shape, const std::string& light = "") {
    return "materials:\n  white: {type: diffuse}\nshapes:\n  - " +
           (shape.empty()
                ? "{type: sphere, center: [0, 0, 0], radius: 1, material: white}"
                : shape) +
           "\nlights:\n  - " +
           (light.empty() ? "{type: point, position: [0, 5, 0]}" : light) + "\n";
}

template <class Load>
std::string error_from(Load load) {
    try {
        load();
    } catch (const SceneError& e) {
        return e.what();
    }
    return "(loaded without error)";
}

std::string error_of(const std::string& yaml, const std::vector<apm::Override>& ov = {}) {
    return error_from([&] { apm::load_scene_from_string(yaml, "t.yaml", ov); });
}

std::string error_of_file(const std::string& path) {
    return error_from([&] { apm::load_scene(path); });
}

std::string replace(std::string s, const std::string& what, const std::string& with) {
    s.replace(s.find(what), what.size(), with);
    return s;
}

// One line, short enough for a terminal (a few quoted values of kMaxEchoBytes at most).
void expect_one_short_line(const std::string& message) {
    EXPECT_EQ(message.find_first_of("\r\n"), std::string::npos) << message;
    EXPECT_LE(message.size(), 400u) << message.substr(0, 400);
}

}  // namespace

// ---------------------------------------------------------------------------
// Scene extent

// Every coordinate field, with X where the value under test goes.
const std::vector<std::string> kCoordinateFields = {
    "shapes:sphere center|{type: sphere, center: [0, X, 0], radius: 1, material: white}",
    "shapes:sphere radius|{type: sphere, center: [0, 0, 0], radius: X, material: white}",
    "shapes:quad corner|{type: quad, corner: [X, 0, 0], edge1: [1, 0, 0], edge2: [0, 1, "
    "0], "
    "material: white}",
    "shapes:quad edge|{type: quad, corner: [0, 0, 0], edge1: [X, 0, 0], edge2: [0, 1, "
    "0], "
    "material: white}",
    "shapes:box max|{type: box, min: [0, 0, 0], max: [1, 1, X], material: white}",
    "shapes:mesh translate|{type: mesh, file: scenes/meshes/icosahedron.obj, translate: "
    "[0, "
    "0, X], material: white}",
    "lights:area center|{type: area, center: [0, X, 0], edge1: [1, 0, 0], edge2: [0, 0, "
    "1]}",
    "lights:area edge|{type: area, corner: [0, 5, 0], edge1: [X, 0, 0], edge2: [0, 0, "
    "1]}",
    "lights:point position|{type: point, position: [X, 0, 0]}",
    "camera:camera position|{position: [0, 0, X]}",
};

std::string scene_with_field(const std::string& field, const std::string& value) {
    const std::string where = field.substr(0, field.find(':'));
    const std::string entry = replace(field.substr(field.find('|') + 1), "X", value);
    if (where == "shapes") return scene(entry);
    if (where == "lights") return scene("", entry);
    return scene("") + "camera: " + entry + "\n";
}

TEST(SceneLimits, EveryCoordinateIsBoundedByTheSceneExtent) {
    ASSERT_EQ(apm::kMaxCoordinate, 1e7);
    for (const std::string& field : kCoordinateFields) {
        SCOPED_TRACE(field);
        // At the bound it loads (the mesh translate at 1e7 moves vertices past it).
        if (field.find("mesh") == std::string::npos)
            EXPECT_EQ(error_of(scene_with_field(field, "1e7")), "(loaded without error)");
        // 3.4e38 passed and tripped an Embree assertion; 1e19...1e38 rendered black.
        for (const char* bad : {"10000001", "1e19", "3.4e38", "-3.4e38"}) {
            std::string e = error_of(scene_with_field(field, bad));
            EXPECT_NE(e.find("t.yaml:"), std::string::npos) << e;  // file:line:col
            EXPECT_NE(e.find("scene extent"), std::string::npos) << e;
            EXPECT_NE(e.find(std::string("got ") + bad), std::string::npos) << e;
        }
    }
}

TEST(SceneLimits, CoordinateMessageNamesThePosition) {
    EXPECT_EQ(
        error_of(scene("{type: sphere, center: [0, 3.4e38, 0], radius: 1, material: "
                       "white}")),
        "t.yaml:4:32: center of sphere must be within the scene extent, |x| <= 1e7, "
        "got 3.4e38");
    EXPECT_EQ(
        error_of(scene("{type: sphere, center: [0, 0, 0], radius: 1e19, material: "
                       "white}")),
        "t.yaml:4:47: radius of sphere must be in (0, 1e7] (the scene extent), got 1e19");
}

TEST(SceneLimits, MeshVerticesAreBoundedAfterTheirTransform) {
    TempDir dir;
    dir.write("m.obj", "v 0 0 0\nv 1 0 0\n\nv 0 1 0\nf 1 2 3\n");
    const std::string mesh =
        "{type: mesh, file: m.obj, scale: S, translate: [T, 0, 0], "
        "material: white}";
    auto with = [&](const char* s, const char* t) {
        return dir.write("s.yaml", scene(replace(replace(mesh, "S", s), "T", t)));
    };
    EXPECT_EQ(error_of_file(with("1", "0")), "(loaded without error)");
    EXPECT_EQ(error_of_file(with("1e7", "0")), "(loaded without error)");
    // Line 2's vertex (1, 0, 0) lands at 2e7.
    EXPECT_EQ(error_of_file(with("1e7", "1e7")),
              dir.file("s.yaml") + ":4:24: mesh " + dir.file("m.obj") +
                  ":2: vertex at [20000000, 0, 0] after scale and translate "
                  "is outside the scene extent (|x| <= 1e+07)");
}

// ---------------------------------------------------------------------------
// Bad OBJ data names the OBJ file and line

struct ObjCase {
    const char* name;
    std::string obj;
    std::string message;  // after "ORIGIN:"
};

TEST(SceneLimits, BadObjDataNamesTheLine) {
    const std::vector<ObjCase> cases = {
        {"nan", "v 0 0 0\nv nan nan nan\nv 0 1 0\nf 1 2 3\n",
         "2: vertex coordinate 'nan' is not a finite number"},
        {"inf", "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n",
         "3: vertex coordinate 'inf' is not a finite number"},
        {"overflow", "v 1e39 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
         "1: vertex coordinate '1e39' is not a finite number"},
        {"missing coordinate", "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n",
         "2: a vertex needs 3 coordinates (4 with a weight, 6 with a colour), got 2"},
        // atoi() wrapped 10^20 round to -1: the last vertex.
        {"huge index", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 100000000000000000000\n",
         "4: '100000000000000000000' refers to no vertex (the file has 3 before this "
         "line "
         "and 3 in all)"},
        {"negative past the start", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n",
         "4: '-4' refers to no vertex (the file has 3 before this line and 3 in all)"},
        {"zero index", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n",
         "4: '0' refers to no vertex (the file has 3 before this line and 3 in all)"},
        {"bad normal index", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//1\n",
         "5: '2//2' refers to no normal (the file has 1 before this line and 1 in all)"},
        {"junk index", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3x\n",
         "4: '3x' refers to no vertex (the file has 3 before this line and 3 in all)"},
        {"crlf lines", "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 4\r\n",
         "4: '4' refers to no vertex (the file has 3 before this line and 3 in all)"},
    };
    for (const ObjCase& c : cases) {
        SCOPED_TRACE(c.name);
        EXPECT_EQ(error_from([&] { apm::import_mesh(c.obj, "m.obj", "m.obj", false); }),
                  "m.obj:" + c.message);
    }
}

TEST(SceneLimits, ObjErrorsFollowTheSceneEntry) {
    TempDir dir;
    dir.write("nan.obj", "v 0 0 0\nv nan nan nan\nv 0 1 0\nf 1 2 3\n");
    std::string path =
        dir.write("s.yaml", scene("{type: mesh, file: nan.obj, material: white}"));
    EXPECT_EQ(error_of_file(path),
              path + ":4:24: mesh " + dir.file("nan.obj") +
                  ":2: vertex coordinate 'nan' is not a finite number");
}

TEST(SceneLimits, ShippedMeshStillLoadsWithItsTriangles) {
    apm::Scene s = apm::load_scene(kSource + "/scenes/mesh.yaml");
    EXPECT_EQ(s.triangles.size(), 20u);
}

// ---------------------------------------------------------------------------
// YAML: one document, bounded depth, short echoes

TEST(SceneLimits, SecondYamlDocumentIsAnError) {
    EXPECT_EQ(error_of(scene("") + "---\nimage: {width: 10}\n"),
              "t.yaml:7:1: a second YAML document starts here (a scene file holds one)");
    EXPECT_EQ(error_of("---\n" + scene("")), "(loaded without error)");  // one, explicit
    EXPECT_EQ(error_of(scene("") + "...\n"), "(loaded without error)");
}

TEST(SceneLimits, NestingDepthIsBounded) {
    auto nested = [](int depth) {
        return "image: " + std::string(size_t(depth - 1), '[') +
               std::string(size_t(depth - 1), ']') + "\n";
    };
    // 64 levels (the top-level map is one) parse, and fail as a wrong value.
    EXPECT_EQ(error_of(nested(64)),
              "t.yaml:1:8: image must be a map of keys, got a list of 1 item");
    EXPECT_EQ(error_of(nested(65)),
              "t.yaml:1:71: maps and lists nested more than 64 deep");
    // Far deeper fails the same way at once (yaml-cpp alone said only "bad file").
    const auto t0 = std::chrono::steady_clock::now();
    EXPECT_EQ(error_of(nested(100000)),
              "t.yaml:1:71: maps and lists nested more than 64 deep");
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
    // A --set value too.
    std::string e = error_of(scene(""), {{"image", std::string(1000, '[')}});
    EXPECT_NE(e.find("nested more than 64 deep"), std::string::npos) << e;
    expect_one_short_line(e);
}

TEST(SceneLimits, EchoedValuesAreCutToOneShortLine) {
    // A 10 MB bad value was echoed whole.
    const std::string huge(10'000'000, 'x');
    std::string e = error_of(scene("") + "image: {width: " + huge + "}\n");
    EXPECT_EQ(e, "t.yaml:7:16: image.width must be an integer, got '" +
                     std::string(apm::kMaxEchoBytes, 'x') + "...'");
    const std::string long_name(100'000, 'y');
    e = error_of(scene(
        "{type: sphere, center: [0, 0, 0], radius: 1, material: " + long_name + "}"));
    EXPECT_EQ(e, "t.yaml:4:60: unknown material '" +
                     std::string(apm::kMaxEchoBytes, 'y') + "...' (defined: white)");
    // A multi-line quoted key stays on one line.
    e = error_of(scene("") + "\"a\\nb\\x01\": 1\n");
    EXPECT_EQ(e, "t.yaml:7:1: unknown key 'a\\nb\\x01' at top level");
    // --set echoes its value cut too.
    e = error_of(scene(""), {{"image.width", long_name}});
    expect_one_short_line(e);
    // Binary junk gave a 65,660-byte message.
    std::mt19937 rng(12);
    for (int trial = 0; trial < 20; ++trial) {
        std::string junk(65536, '\0');
        for (char& c : junk) c = char(rng());
        e = error_of(junk);
        SCOPED_TRACE(trial);
        expect_one_short_line(e);
    }
}

// ---------------------------------------------------------------------------
// Files: regular, bounded, never blocking

TEST(SceneLimits, FifoAsSceneFailsAtOnce) {
    TempDir dir;
    const std::string fifo = dir.file("scene.yaml");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    auto result = std::async(std::launch::async, [&] { return error_of_file(fifo); });
    if (result.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
        // Unblock the reader so that the test ends (it failed already).
        int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
        ADD_FAILURE() << "loading a FIFO did not return within 10 s";
        if (fd >= 0) ::close(fd);
    }
    EXPECT_EQ(result.get(),
              fifo + ": scene file is not a regular file (a FIFO, device or socket)");
}

TEST(SceneLimits, DeviceAsSceneIsRefused) {
    // /dev/zero grew without bound.
    EXPECT_EQ(error_of_file("/dev/zero"),
              "/dev/zero: scene file is not a regular file (a FIFO, device or socket)");
}

TEST(SceneLimits, SceneFileOverTheSizeCapIsRefusedUnread) {
    TempDir dir;
    const std::string path = dir.file("big.yaml");
    {
        // Sparse: no disk space, and nothing is read.
        int fd = ::open(path.c_str(), O_CREAT | O_WRONLY, 0600);
        ASSERT_GE(fd, 0);
        ASSERT_EQ(::ftruncate(fd, off_t(apm::kMaxInputFileBytes + 1)), 0);
        ::close(fd);
    }
    EXPECT_EQ(error_of_file(path),
              path + ": scene file is larger than the limit of 1 GiB");
}

TEST(SceneLimits, MeshPathsThatAreNoRegularFile) {
    TempDir dir;
    fs::create_directories(dir.path() / "folder.obj");
    ASSERT_EQ(::mkfifo(dir.file("fifo.obj").c_str(), 0600), 0);
    auto error_for = [&](const std::string& file) {
        return error_of_file(dir.write(
            "s.yaml", scene("{type: mesh, file: " + file + ", material: white}")));
    };
    const std::string at = dir.file("s.yaml") + ":4:24: ";
    EXPECT_EQ(error_for("folder.obj"),
              at + "mesh file 'folder.obj' is a folder (looked for '" +
                  dir.file("folder.obj") + "')");
    EXPECT_EQ(error_for("missing.obj"),
              at + "mesh file 'missing.obj' not found (looked for '" +
                  dir.file("missing.obj") + "')");
    EXPECT_EQ(error_for("fifo.obj"),
              at +
                  "mesh file 'fifo.obj' is not a regular file (a FIFO, "
                  "device or socket) (looked for '" +
                  dir.file("fifo.obj") + "')");
    EXPECT_EQ(
        error_for("/dev/zero"),
        at + "mesh file '/dev/zero' is not a regular file (a FIFO, device or socket) "
             "(looked for '/dev/zero')");
}

// ---------------------------------------------------------------------------
// The fuzz corpus: every file there (the crash reproducers among them) loads or fails
// with one short error line.

std::vector<fs::path> corpus(const std::string& harness) {
    std::vector<fs::path> files;
    for (const auto& e :
         fs::directory_iterator(kSource + "/tests/fuzz/corpus/" + harness))
        files.push_back(e.path());
    return files;
}

TEST(SceneFuzzCorpus, SceneInputsLoadOrFailWithOneLine) {
    auto files = corpus("scene");
    ASSERT_GE(files.size(), 5u);
    for (const fs::path& f : files) {
        SCOPED_TRACE(f.string());
        const std::string input = apm::test::read_file(f);
        // The harness's format: YAML, then after a NUL byte one --set override a line.
        const size_t nul = input.find('\0');
        std::string e = error_from([&] {
            std::vector<apm::Override> ov;
            if (nul != std::string::npos) {
                std::string rest = input.substr(nul + 1);
                size_t start = 0;
                while (start < rest.size()) {
                    size_t eol = std::min(rest.find('\n', start), rest.size());
                    ov.push_back(apm::parse_override(rest.substr(start, eol - start)));
                    start = eol + 1;
                }
            }
            apm::load_scene_from_string(input.substr(0, nul), "fuzz.yaml", ov);
        });
        expect_one_short_line(e);
    }
}

TEST(SceneFuzzCorpus, MeshInputsLoadOrFailWithOneLine) {
    auto files = corpus("mesh");
    ASSERT_GE(files.size(), 3u);
    for (const fs::path& f : files) {
        SCOPED_TRACE(f.string());
        std::string e = error_from(
            [&] { apm::import_mesh(apm::test::read_file(f), f, "fuzz", false); });
        expect_one_short_line(e);
    }
}
