// The viewer's reload of a render that changes on disk (viewer/core/file_watch.h): a
// progressive render's checkpoints are whole sets renamed onto the names, so a new set
// is read once, a temporary being written beside it never, and a set caught between
// its renames (a new EXR, the old stats) not until it is whole.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "engine/output/output_set.h"
#include "tests/support/files.h"
#include "viewer/core/file_watch.h"
#include "viewer/core/render_data.h"
#include "viewer/testing/synthetic.h"

namespace fs = std::filesystem;
using namespace apm::viewer;
using namespace std::chrono_literals;
namespace syn = apm::viewer::fixtures;

namespace {

constexpr int W = 12, H = 8;

RenderData scaled(const RenderData& d, float k) {
    RenderData out = d;
    for (float& v : out.frame.beauty) v *= k;
    return out;
}

// Renames a copy of `from` onto `to`, as the engine's writers do.
void rename_copy(const std::string& from, const std::string& to) {
    const std::string tmp = apm::temporary_name(to);
    fs::copy_file(from, tmp);
    fs::rename(tmp, to);
}

}  // namespace

TEST(ViewerWatch, StampsTellANewFileFromTheSameOne) {
    apm::test::TempDir dir;
    const std::string f = dir.file("a");
    EXPECT_FALSE(stamp_of(f).exists);
    { std::ofstream(f) << "one"; }
    const FileStamp first = stamp_of(f);
    EXPECT_TRUE(first.exists);
    EXPECT_EQ(stamp_of(f), first);
    { std::ofstream(dir.file("b")) << "one"; }
    fs::rename(dir.file("b"), f);  // same size, maybe the same mtime: a new inode
    EXPECT_NE(stamp_of(f), first);
}

TEST(ViewerWatch, ReloadsEachNewSetOnceAndNeverATemporary) {
    apm::test::TempDir dir;
    const RenderData a = load_render(
        syn::write_synthetic(syn::make_synthetic(W, H), dir.file("src"), "r"));
    const std::string exr = dir.file("watched/r.exr");
    RenderData first = a;
    save_render(first, exr);  // a whole set with its manifest, as a checkpoint is

    RenderWatch watch(exr, 1s);
    auto t = RenderWatch::Clock::now();
    EXPECT_FALSE(reload_if_changed(watch, t));  // nothing new

    // The next checkpoint being written: its temporary beside the EXR, half done.
    const std::string partial = apm::temporary_name(exr);
    { std::ofstream(partial) << "the first half of an EXR"; }
    t += 1s;
    EXPECT_FALSE(reload_if_changed(watch, t));
    fs::remove(partial);

    // The checkpoint renamed in: read once, at the first poll a second on.
    RenderData second = scaled(a, 2);
    save_render(second, exr);
    t += 500ms;
    EXPECT_FALSE(reload_if_changed(watch, t));  // within the poll interval
    t += 500ms;
    std::optional<RenderData> got = reload_if_changed(watch, t);
    ASSERT_TRUE(got);
    EXPECT_EQ(got->frame.beauty, second.frame.beauty);
    EXPECT_NE(got->frame.beauty, first.frame.beauty);
    t += 1s;
    EXPECT_FALSE(reload_if_changed(watch, t));  // already read

    // A set caught between its renames: the new EXR, still the old stats. Not read
    // until the rest, the stats last, are there too.
    RenderData third = scaled(a, 3);
    save_render(third, dir.file("next/r.exr"));
    rename_copy(dir.file("next/r.exr"), exr);
    t += 1s;
    EXPECT_FALSE(reload_if_changed(watch, t));
    for (const char* name : {"r.png", "r.photons", "r.stats.json"})  // the stats last
        if (fs::exists(dir.file(std::string("next/") + name)))
            rename_copy(dir.file(std::string("next/") + name),
                        dir.file(std::string("watched/") + name));
    t += 1s;
    got = reload_if_changed(watch, t);
    ASSERT_TRUE(got);
    EXPECT_EQ(got->frame.beauty, third.frame.beauty);

    // The EXR gone (replaced later, or deleted): the render on show stays.
    fs::remove(exr);
    t += 1s;
    EXPECT_FALSE(reload_if_changed(watch, t));
}
