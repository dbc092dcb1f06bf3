// Output files: EXR layers read back with OIIO, PNG tone mapping against an
// independent sRGB computation, atomic writes, the JSON and photon dump formats.
#include <OpenImageIO/imageio.h>
#include <fcntl.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <set>
#include <sstream>

#include "engine/output/layers.h"
#include "engine/output/output_set.h"
#include "engine/output/srgb.h"
#include "engine/output/writers.h"
#include "tests/support/files.h"

namespace apm {
namespace {

namespace fs = std::filesystem;
using test::read_file;
using test::TempDir;

Frame random_frame(int w, int h, uint32_t seed) {
    Frame f;
    f.resize(w, h);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-10.0f, 10.0f);
    for (std::vector<float>* v :
         {&f.beauty, &f.direct, &f.caustic, &f.indirect, &f.refine_aa, &f.refine_shade,
          &f.refine_shadow, &f.refine_highlight, &f.photon_density, &f.variance})
        for (float& x : *v) x = u(rng);
    // Values a half-float or lossy path would change.
    f.beauty[0] = 1e-30f;
    f.beauty[1] = 123456.789f;
    f.beauty[2] = 0.1f;
    f.photon_density[0] = 3.0e38f;
    return f;
}

// ---- Frame and paths ----

TEST(Frame, ResizeAllocatesZeroedLayers) {
    Frame f = random_frame(3, 2, 1);
    f.resize(4, 5);
    EXPECT_EQ(f.width, 4);
    EXPECT_EQ(f.height, 5);
    for (const std::vector<float>* v :
         {&f.beauty, &f.direct, &f.caustic, &f.indirect, &f.variance}) {
        ASSERT_EQ(v->size(), 60u);
        for (float x : *v) EXPECT_EQ(x, 0.0f);
    }
    for (const std::vector<float>* v : {&f.refine_aa, &f.refine_shade, &f.refine_shadow,
                                        &f.refine_highlight, &f.photon_density}) {
        ASSERT_EQ(v->size(), 20u);
        for (float x : *v) EXPECT_EQ(x, 0.0f);
    }
}

TEST(OutputPaths, FromExr) {
    OutputPaths p = OutputPaths::from_exr("out/x.exr");
    EXPECT_EQ(p.exr, "out/x.exr");
    EXPECT_EQ(p.png, "out/x.png");
    EXPECT_EQ(p.stats, "out/x.stats.json");
    EXPECT_EQ(p.photons, "out/x.photons.ply");
    OutputPaths q = OutputPaths::from_exr("out/render.v2");
    EXPECT_EQ(q.exr, "out/render.v2.exr");
    EXPECT_EQ(q.png, "out/render.v2.png");
    EXPECT_EQ(q.stats, "out/render.v2.stats.json");
    EXPECT_EQ(q.photons, "out/render.v2.photons.ply");
}

TEST(OutputPaths, TheExtensionChoosesTheFormat) {
    EXPECT_EQ(image_format("a/x.exr"), ImageFormat::exr);
    EXPECT_EQ(image_format("x.EXR"), ImageFormat::exr);
    EXPECT_EQ(image_format("x.png"), ImageFormat::png);
    EXPECT_EQ(image_format("x.jpg"), ImageFormat::jpeg);
    EXPECT_EQ(image_format("x.JPEG"), ImageFormat::jpeg);
    for (const char* bad : {"x.tif", "x", "x.exr.bak", ".png", "x.v2"}) {
        try {
            image_format(bad);
            ADD_FAILURE() << bad << " accepted";
        } catch (const OutputError& e) {
            EXPECT_EQ(
                std::string(e.what()),
                std::string("cannot write ") + bad +
                    ": unknown image extension (expected .exr, .png, .jpg or .jpeg)");
        }
    }
    OutputPaths png = OutputPaths::from_image("out/x.png");
    EXPECT_EQ(png.png, "out/x.png");
    EXPECT_EQ(png.stats, "out/x.stats.json");
    EXPECT_EQ(png.photons, "out/x.photons.ply");
    OutputPaths jpeg = OutputPaths::from_image("out/run.v2.jpeg");
    EXPECT_EQ(jpeg.stats, "out/run.v2.stats.json");
    EXPECT_EQ(OutputPaths::from_image("X.EXR").exr, "X.EXR");
    EXPECT_EQ(OutputPaths::from_image("X.EXR").stats, "X.stats.json");
    EXPECT_THROW(OutputPaths::from_image("out/x.png.tmp"), OutputError);
}

// ---- Layers ----

std::vector<std::string> names_of(const std::vector<const FrameLayer*>& layers) {
    std::vector<std::string> names;
    for (const FrameLayer* l : layers) names.push_back(l->name);
    return names;
}

TEST(Layers, SelectionByGroupOrList) {
    using V = std::vector<std::string>;
    EXPECT_EQ(select_layers("all"), all_layers());
    EXPECT_EQ(names_of(select_layers("beauty")), V{"beauty"});
    EXPECT_EQ(names_of(select_layers("refine")),
              (V{"beauty", "refine.aa", "refine.shade", "refine.shadow",
                 "refine.highlight", "refine.indirect"}));
    // A list comes back in the table's order, without repeats.
    EXPECT_EQ(names_of(select_layers("refine.aa,caustic,refine.aa")),
              (V{"caustic", "refine.aa"}));
    EXPECT_EQ(names_of(select_layers("photons.density,refine")),
              (V{"beauty", "refine.aa", "refine.shade", "refine.shadow",
                 "refine.highlight", "refine.indirect", "photons.density"}));
    EXPECT_EQ(exr_channel_names(select_layers("refine.aa,caustic")),
              (V{"caustic.R", "caustic.G", "caustic.B", "refine.aa"}));
    for (const char* bad : {"", "beauty,", "Beauty", "refine.", "R", "all,bogus"}) {
        try {
            select_layers(bad);
            ADD_FAILURE() << "'" << bad << "' accepted";
        } catch (const std::invalid_argument& e) {
            const std::string msg = e.what();
            EXPECT_EQ(msg.rfind("unknown layer '", 0), 0u) << msg;
            EXPECT_NE(
                msg.find("beauty, direct, caustic, indirect, refine.aa, refine.shade, "
                         "refine.shadow, refine.highlight, refine.indirect, "
                         "photons.density, variance"),
                std::string::npos)
                << msg;
        }
    }
}

// ---- EXR ----

TEST(WriteExr, RoundTripChannelsBitExact) {
    TempDir dir;
    const std::string path = dir.file("x.exr");
    const Frame f = random_frame(7, 5, 42);
    write_exr(path, f);
    EXPECT_EQ(dir.entries(), std::set<std::string>{"x.exr"});

    auto in = OIIO::ImageInput::open(path);
    ASSERT_TRUE(in) << OIIO::geterror();
    const OIIO::ImageSpec& spec = in->spec();
    EXPECT_EQ(spec.width, 7);
    EXPECT_EQ(spec.height, 5);
    const std::vector<std::string> want = {"R",
                                           "G",
                                           "B",
                                           "direct.R",
                                           "direct.G",
                                           "direct.B",
                                           "caustic.R",
                                           "caustic.G",
                                           "caustic.B",
                                           "indirect.R",
                                           "indirect.G",
                                           "indirect.B",
                                           "refine.aa",
                                           "refine.shade",
                                           "refine.shadow",
                                           "refine.highlight",
                                           "refine.indirect",
                                           "photons.density",
                                           "variance.R",
                                           "variance.G",
                                           "variance.B"};
    ASSERT_EQ(spec.nchannels, int(want.size()));
    EXPECT_EQ(exr_channel_names(), want);  // the layer table is the documented list
    // OpenEXR stores a part's channels sorted by name whatever order they were written
    // in, and OIIO lists them beauty first, then layer by layer (R, G, B within a
    // layer): this is the order every reader sees (docs/OUTPUTS.md).
    const std::vector<std::string> read_order = {"R",
                                                 "G",
                                                 "B",
                                                 "caustic.R",
                                                 "caustic.G",
                                                 "caustic.B",
                                                 "direct.R",
                                                 "direct.G",
                                                 "direct.B",
                                                 "indirect.R",
                                                 "indirect.G",
                                                 "indirect.B",
                                                 "photons.density",
                                                 "refine.aa",
                                                 "refine.highlight",
                                                 "refine.indirect",
                                                 "refine.shade",
                                                 "refine.shadow",
                                                 "variance.R",
                                                 "variance.G",
                                                 "variance.B"};
    EXPECT_EQ(spec.channelnames, read_order);
    EXPECT_EQ(std::set<std::string>(spec.channelnames.begin(), spec.channelnames.end()),
              std::set<std::string>(want.begin(), want.end()));
    for (int c = 0; c < spec.nchannels; ++c)
        EXPECT_EQ(spec.channelformat(c), OIIO::TypeDesc::FLOAT) << spec.channelnames[c];

    std::vector<float> px(size_t(7) * 5 * spec.nchannels);
    ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()))
        << in->geterror();
    in->close();

    auto layer_value = [&](const std::string& name, size_t i) -> float {
        auto rgb = [&](const std::vector<float>& v, char c) {
            return v[3 * i + (c == 'R' ? 0 : c == 'G' ? 1 : 2)];
        };
        if (name.size() == 1) return rgb(f.beauty, name[0]);
        std::string layer = name.substr(0, name.find('.'));
        char c = name.back();
        if (layer == "direct") return rgb(f.direct, c);
        if (layer == "caustic") return rgb(f.caustic, c);
        if (layer == "indirect") return rgb(f.indirect, c);
        if (layer == "variance") return rgb(f.variance, c);
        if (name == "refine.aa") return f.refine_aa[i];
        if (name == "refine.shade") return f.refine_shade[i];
        if (name == "refine.shadow") return f.refine_shadow[i];
        if (name == "refine.highlight") return f.refine_highlight[i];
        if (name == "refine.indirect") return f.refine_indirect[i];
        if (name == "photons.density") return f.photon_density[i];
        ADD_FAILURE() << "unexpected channel " << name;
        return 0;
    };
    int mismatches = 0;
    for (size_t i = 0; i < size_t(7) * 5; ++i)
        for (int c = 0; c < spec.nchannels; ++c) {
            float got = px[i * spec.nchannels + c];
            float expect = layer_value(spec.channelnames[c], i);
            if (std::memcmp(&got, &expect, sizeof(float)) != 0 && ++mismatches < 10)
                ADD_FAILURE() << spec.channelnames[c] << " pixel " << i << ": " << got
                              << " != " << expect;
        }
    EXPECT_EQ(mismatches, 0);
}

// Every row of kFrameLayers is in the written file under its channel names, holding
// that row's Frame member, and the file has no other channel.
TEST(WriteExr, LayerTableNamesTheWrittenChannels) {
    TempDir dir;
    const std::string path = dir.file("x.exr");
    const int w = 4, h = 3;
    const Frame f = random_frame(w, h, 7);
    write_exr(path, f);
    auto in = OIIO::ImageInput::open(path);
    ASSERT_TRUE(in) << OIIO::geterror();
    const OIIO::ImageSpec spec = in->spec();
    std::vector<float> px(size_t(w) * h * spec.nchannels);
    ASSERT_TRUE(
        in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
    in->close();
    std::set<std::string> named;
    for (const FrameLayer& layer : kFrameLayers) {
        const std::vector<std::string> names = channel_names(layer);
        ASSERT_EQ(int(names.size()), layer.channels) << layer.name;
        const std::vector<float>& v = f.*layer.data;
        for (int c = 0; c < layer.channels; ++c) {
            named.insert(names[c]);
            const int index = spec.channelindex(names[c]);
            ASSERT_GE(index, 0) << names[c] << " missing from the EXR";
            for (size_t i = 0; i < size_t(w) * h; ++i)
                ASSERT_EQ(px[i * spec.nchannels + index], v[i * layer.channels + c])
                    << names[c] << " pixel " << i;
        }
    }
    EXPECT_EQ(named,
              std::set<std::string>(spec.channelnames.begin(), spec.channelnames.end()));
}

TEST(WriteExr, BadFrameLeavesExistingFileUntouched) {
    TempDir dir;
    const std::string path = dir.file("x.exr");
    { std::ofstream(path) << "previous"; }
    Frame f = random_frame(4, 4, 3);
    f.caustic.pop_back();  // a layer of the wrong size
    EXPECT_THROW(write_exr(path, f), OutputError);
    EXPECT_EQ(read_file(path), "previous");
    EXPECT_EQ(dir.entries(), std::set<std::string>{"x.exr"});
}

TEST(WriteExr, ChosenLayersOnly) {
    TempDir dir;
    const Frame f = random_frame(3, 2, 11);
    const std::string path = dir.file("x.exr");
    ExrContents beauty;
    beauty.layers = select_layers("beauty");
    write_exr(path, f, beauty);
    {
        auto in = OIIO::ImageInput::open(path);
        ASSERT_TRUE(in) << OIIO::geterror();
        EXPECT_EQ(in->spec().channelnames, (std::vector<std::string>{"R", "G", "B"}));
        std::vector<float> px(3 * 2 * 3);
        ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::FLOAT, px.data()));
        EXPECT_EQ(px, f.beauty);
    }
    ExrContents two;
    two.layers = select_layers("refine.aa,caustic");
    write_exr(path, f, two);
    auto in = OIIO::ImageInput::open(path);
    ASSERT_TRUE(in) << OIIO::geterror();
    const OIIO::ImageSpec& spec = in->spec();
    EXPECT_EQ(spec.channelnames, (std::vector<std::string>{"caustic.R", "caustic.G",
                                                           "caustic.B", "refine.aa"}));
    std::vector<float> px(3 * 2 * 4);
    ASSERT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeDesc::FLOAT, px.data()));
    for (size_t i = 0; i < 6; ++i) {
        for (int c = 0; c < 3; ++c) EXPECT_EQ(px[4 * i + c], f.caustic[3 * i + c]);
        EXPECT_EQ(px[4 * i + 3], f.refine_aa[i]);
    }
    ExrContents none;
    none.layers.clear();
    EXPECT_THROW(write_exr(dir.file("none.exr"), f, none), OutputError);
    EXPECT_EQ(dir.entries(), std::set<std::string>{"x.exr"});
}

// (x, y, z, 1) M, divided by w: Imath's row-vector convention, as OpenEXR readers apply
// worldToCamera and worldToNDC.
std::array<double, 3> apply_matrix(const float* m, std::array<double, 3> p) {
    double r[4];
    for (int j = 0; j < 4; ++j)
        r[j] =
            p[0] * m[0 * 4 + j] + p[1] * m[1 * 4 + j] + p[2] * m[2 * 4 + j] + m[12 + j];
    return {r[0] / r[3], r[1] / r[3], r[2] / r[3]};
}

// A camera at (1, 2, 3) looking down -z, right +x, image-plane half-extents 2 and 1.
abi::Camera axis_camera() {
    abi::Camera cam{};
    cam.origin = {1, 2, 3};
    cam.forward = {0, 0, -1};
    cam.right = {2, 0, 0};
    cam.up = {0, 1, 0};
    cam.width = 40;
    cam.height = 20;
    return cam;
}

TEST(WriteExr, HeaderAttributesRoundTrip) {
    TempDir dir;
    const std::string path = dir.file("x.exr");
    ExrContents c;
    const nlohmann::json settings = {{"image", {{"width", 3}}}, {"fov", 0.1}};
    c.strings = {{"apm:version", "1.2.3"}, {"apm:settings", settings.dump()}};
    c.camera = axis_camera();
    write_exr(path, random_frame(3, 2, 5), c);
    auto in = OIIO::ImageInput::open(path);
    ASSERT_TRUE(in) << OIIO::geterror();
    const OIIO::ImageSpec& spec = in->spec();
    EXPECT_EQ(spec.get_string_attribute("apm:version"), "1.2.3");
    EXPECT_EQ(
        nlohmann::json::parse(std::string(spec.get_string_attribute("apm:settings"))),
        settings);
    float w2c[16], w2n[16];
    ASSERT_TRUE(spec.getattribute("worldToCamera", OIIO::TypeDesc::TypeMatrix44, w2c));
    ASSERT_TRUE(spec.getattribute("worldToNDC", OIIO::TypeDesc::TypeMatrix44, w2n));
    // 4 in front, 1 right and 0.5 up of the eye: camera space (1, 0.5, 4), +z forward;
    // on the image plane (1/4) / 2 right and (0.5/4) / 1 up of the centre.
    const std::array<double, 3> p = {2, 2.5, -1};
    const auto cam = apply_matrix(w2c, p), ndc = apply_matrix(w2n, p);
    EXPECT_NEAR(cam[0], 1, 1e-6);
    EXPECT_NEAR(cam[1], 0.5, 1e-6);
    EXPECT_NEAR(cam[2], 4, 1e-6);
    EXPECT_NEAR(ndc[0], (1 + 0.125) / 2, 1e-6);
    EXPECT_NEAR(ndc[1], (1 - 0.125) / 2, 1e-6);
    EXPECT_NEAR(ndc[2], 0.25, 1e-6);  // 1 / depth
    // The eye's axis lands on the image centre; the corners of the view on NDC 0 and 1.
    const auto centre = apply_matrix(w2n, {1, 2, -7});
    EXPECT_NEAR(centre[0], 0.5, 1e-6);
    EXPECT_NEAR(centre[1], 0.5, 1e-6);
    const auto top_left = apply_matrix(w2n, {1 - 2 * 10, 2 + 1 * 10, 3 - 10});
    EXPECT_NEAR(top_left[0], 0, 1e-6);
    EXPECT_NEAR(top_left[1], 0, 1e-6);
}

// ---- PNG ----

// sRGB 8-bit code of a linear value, computed independently (double precision).
int srgb8(double linear, double exposure) {
    double v = std::min(1.0, std::max(0.0, linear * std::pow(2.0, exposure)));
    double s = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
    return int(std::floor(s * 255.0 + 0.5));
}

TEST(WritePng, ToneMappingMatchesSrgb) {
    TempDir dir;
    const std::vector<float> values = {0.0f, 0.002f, 0.5f, 1.0f, 2.0f};
    Frame f;
    f.resize(int(values.size()), 2);
    for (size_t i = 0; i < values.size(); ++i)
        for (int row = 0; row < 2; ++row) {
            // Distinct channels (and rows) so that an order mix-up shows.
            size_t p = 3 * (row * values.size() + i);
            f.beauty[p + 0] = values[i];
            f.beauty[p + 1] = row == 0 ? values[i] * 0.25f : 0.0f;
            f.beauty[p + 2] = row == 0 ? 0.0f : values[i] * 0.5f;
        }
    for (float exposure : {0.0f, 1.0f}) {
        const std::string path = dir.file("p.png");
        write_png_preview(path, f, exposure);
        auto in = OIIO::ImageInput::open(path);
        ASSERT_TRUE(in) << OIIO::geterror();
        ASSERT_EQ(in->spec().nchannels, 3);
        ASSERT_EQ(in->spec().width, f.width);
        ASSERT_EQ(in->spec().height, f.height);
        std::vector<uint8_t> px(f.beauty.size());
        ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
        for (size_t k = 0; k < px.size(); ++k)
            EXPECT_EQ(int(px[k]), srgb8(f.beauty[k], exposure))
                << "value " << f.beauty[k] << " exposure " << exposure;
    }
    // Spot checks that pin the independent formula itself.
    EXPECT_EQ(srgb8(0.002, 0), 7);  // linear segment: 12.92 * 0.002 * 255 = 6.59
    EXPECT_EQ(srgb8(0.5, 0), 188);  // 187.52
    EXPECT_EQ(srgb8(0.5, 1), 255);
    EXPECT_EQ(srgb8(0.002, 1), 13);  // 0.004 is past the linear segment: 12.94
    EXPECT_EQ(dir.entries(), std::set<std::string>{"p.png"});
}

TEST(WritePng, JpegIsTheSameToneMappedBeauty) {
    TempDir dir;
    Frame f;
    f.resize(16, 8);
    for (size_t i = 0; i < f.beauty.size(); ++i) f.beauty[i] = 0.3f;  // flat grey
    const std::string path = dir.file("p.jpg");
    write_preview(path, ImageFormat::jpeg, f, 0);
    auto in = OIIO::ImageInput::open(path);
    ASSERT_TRUE(in) << OIIO::geterror();
    EXPECT_STREQ(in->format_name(), "jpeg");
    ASSERT_EQ(in->spec().nchannels, 3);
    EXPECT_EQ(in->spec().format, OIIO::TypeDesc::UINT8);
    std::vector<uint8_t> px(f.beauty.size());
    ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
    for (uint8_t v : px) EXPECT_NEAR(int(v), srgb8(0.3, 0), 1);  // lossy, flat: near
    EXPECT_THROW(write_preview(dir.file("p.exr"), ImageFormat::exr, f, 0), OutputError);
    EXPECT_EQ(dir.entries(), std::set<std::string>{"p.jpg"});
}

// linear_to_srgb against IEC 61966-2-1 in double precision, over [0, 1] and beyond.
TEST(Srgb, LinearToSrgbIsTheIecTransferFunction) {
    auto oetf = [](double v) {
        v = std::min(1.0, std::max(0.0, v));
        return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
    };
    const int steps = 4096;
    int byte_mismatches = 0;
    for (int i = -8; i <= steps + 8; ++i) {
        const float v = float(i) / steps;
        const float got = linear_to_srgb(v);
        const double want = oetf(v);
        EXPECT_NEAR(got, want, 2e-7) << "linear " << v;
        EXPECT_GE(got, 0.0f);
        EXPECT_LE(got, 1.0f);
        byte_mismatches += to_byte(got) != srgb8(v, 0);
    }
    EXPECT_EQ(byte_mismatches, 0);
    // Around the segment boundary: linear below, the power curve above.
    EXPECT_NEAR(linear_to_srgb(0.003f), 12.92 * double(0.003f), 1e-8);
    EXPECT_NEAR(linear_to_srgb(0.0032f),
                1.055 * std::pow(double(0.0032f), 1 / 2.4) - 0.055, 1e-7);
    EXPECT_EQ(linear_to_srgb(NAN), 0.0f);
    EXPECT_NEAR(linear_to_srgb(INFINITY), 1.0, 2e-7);  // 1.055f - 0.055f in float
    EXPECT_EQ(to_byte(linear_to_srgb(INFINITY)), 255);
    EXPECT_EQ(linear_to_srgb(-INFINITY), 0.0f);
    EXPECT_EQ(to_byte(-1.0f), 0);
    EXPECT_EQ(to_byte(2.0f), 255);
}

// ---- Atomic writes ----

TEST(AtomicFile, UncommittedLeavesNothing) {
    TempDir dir;
    const std::string path = dir.file("a.bin");
    std::string temp;
    {
        AtomicFile file(path);
        temp = file.temp_path();
        EXPECT_EQ(fs::path(temp).parent_path(), fs::path(path).parent_path());
        std::ofstream(temp) << "half";
        EXPECT_TRUE(fs::exists(temp));
    }
    EXPECT_FALSE(fs::exists(path));
    EXPECT_FALSE(fs::exists(temp));
    EXPECT_TRUE(dir.entries().empty());
}

TEST(AtomicFile, CommitReplacesDestination) {
    TempDir dir;
    const std::string path = dir.file("a.bin");
    { std::ofstream(path) << "old"; }
    {
        AtomicFile file(path);
        AtomicFile other(path);
        EXPECT_NE(file.temp_path(), other.temp_path());  // unique temporaries
        std::ofstream(file.temp_path()) << "new";
        EXPECT_EQ(read_file(path), "old");  // untouched until commit
        file.commit();
    }
    EXPECT_EQ(read_file(path), "new");
    EXPECT_EQ(dir.entries(), std::set<std::string>{"a.bin"});
}

// ---- Output sets ----

TEST(OutputSet, TemporariesAreHiddenAndNamedAfterTheirFile) {
    TempDir dir;
    AtomicFile file(dir.file("x.exr"));
    const std::string name = fs::path(file.temp_path()).filename();
    const std::string want = ".x.exr.apm-tmp." + std::to_string(::getpid()) + ".";
    EXPECT_EQ(name.rfind(want, 0), 0u) << name;
    EXPECT_EQ(fs::path(file.temp_path()).parent_path(), dir.path());
}

TEST(OutputSet, CommitRenamesEveryFileAndFailureKeepsThePreviousSet) {
    TempDir dir;
    const std::string exr = dir.file("x.exr"), json = dir.file("x.stats.json");
    {
        OutputSet set;
        write_exr(set.add(exr), random_frame(3, 2, 1));
        write_json(set.add(json), {{"run", 1}});
        EXPECT_EQ(dir.entries().size(), 2u);  // the temporaries only
        EXPECT_FALSE(fs::exists(exr));
        set.commit();
    }
    EXPECT_EQ(dir.entries(), (std::set<std::string>{"x.exr", "x.stats.json"}));
    const std::string old_exr = read_file(exr), old_json = read_file(json);
    {
        // The second write fails (a bad frame): nothing of this set is renamed.
        OutputSet set;
        write_json(set.add(json), {{"run", 2}});
        Frame bad = random_frame(3, 2, 2);
        bad.caustic.pop_back();
        EXPECT_THROW(write_exr(set.add(exr), bad), OutputError);
        EXPECT_THROW(set.add(dir.file("./x.exr")), OutputError);  // named twice
    }
    EXPECT_EQ(read_file(exr), old_exr);
    EXPECT_EQ(read_file(json), old_json);
    EXPECT_EQ(dir.entries(), (std::set<std::string>{"x.exr", "x.stats.json"}));
}

TEST(OutputSet, ManifestHashesEachFileAndFindsAMixedSet) {
    // FIPS 180-2's example: SHA-256("abc").
    TempDir dir;
    EXPECT_EQ(sha256_file(dir.write("abc", "abc")),
              "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    EXPECT_THROW(sha256_file(dir.file("missing")), OutputError);
    auto render = [&](uint32_t seed) {
        OutputSet set;
        write_exr(set.add(dir.file("x.exr")), random_frame(4, 4, seed));
        nlohmann::json stats = {{"outputs", set.manifest(dir.str())}};
        write_json(set.add(dir.file("x.stats.json")), stats);
        set.commit();
        return stats;
    };
    const nlohmann::json first = render(1);
    ASSERT_TRUE(first["outputs"].contains("x.exr")) << first.dump();
    EXPECT_EQ(first["outputs"]["x.exr"]["sha256"], sha256_file(dir.file("x.exr")));
    EXPECT_EQ(first["outputs"]["x.exr"]["bytes"], fs::file_size(dir.file("x.exr")));
    EXPECT_TRUE(mismatched_outputs(first, dir.file("x.stats.json")).empty());
    const std::string first_exr = read_file(dir.file("x.exr"));
    render(2);
    // The first render's EXR beside the second's stats: a mixed set.
    dir.write("x.exr", first_exr);
    const auto stats = nlohmann::json::parse(read_file(dir.file("x.stats.json")));
    EXPECT_EQ(mismatched_outputs(stats, dir.file("x.stats.json")),
              std::vector<std::string>{dir.file("x.exr")});
}

// A PID that is certainly not alive: a child that has exited and been reaped.
long dead_pid() {
    pid_t child = ::fork();
    if (child == 0) ::_exit(0);
    ::waitpid(child, nullptr, 0);
    return child;
}

TEST(OutputSet, StaleTemporariesOfTheSameNameAreRemoved) {
    TempDir dir;
    const long dead = dead_pid(), me = ::getpid();
    auto temp = [&](const std::string& file, long pid) {
        return dir.write(fmt::format(".{}.apm-tmp.{}.0", file, pid), "partial");
    };
    temp("x.exr", dead);                         // its process is gone: stale
    const std::string live = temp("x.exr", me);  // a running render's: kept
    const std::string reused = dir.write(fmt::format(".x.exr.apm-tmp.{}.1", me), "old");
    // Written an hour before this process started: the PID was another's.
    const timespec hour_ago[2] = {{::time(nullptr) - 3600 * 24, 0},
                                  {::time(nullptr) - 3600 * 24, 0}};
    ASSERT_EQ(::utimensat(AT_FDCWD, reused.c_str(), hour_ago, 0), 0);
    temp("y.exr", dead);                                     // another output's
    dir.write(fmt::format(".x.exr.apm-tmp.{}", dead), "?");  // not the pattern
    dir.write("x.exr", "the previous render");
    EXPECT_EQ(remove_stale_temporaries(dir.file("x.exr")), 2);
    EXPECT_EQ(dir.entries(),
              (std::set<std::string>{"x.exr", fs::path(live).filename(),
                                     fmt::format(".y.exr.apm-tmp.{}.0", dead),
                                     fmt::format(".x.exr.apm-tmp.{}", dead)}));
    EXPECT_EQ(read_file(dir.file("x.exr")), "the previous render");
}

TEST(OutputSet, ASignalHandlerRemovesTheRegisteredTemporaries) {
    TempDir dir;
    // In a child: the registry is left claimed, as it is just before _exit.
    auto child = [&] {
        AtomicFile exr(dir.file("x.exr"));
        AtomicFile stats(dir.file("x.stats.json"));
        std::ofstream(exr.temp_path()) << "half";
        std::ofstream(stats.temp_path()) << "half";
        const bool removed = remove_registered_temporaries();
        std::_Exit(removed && dir.entries().empty() ? 0 : 1);
    };
    EXPECT_EXIT(child(), ::testing::ExitedWithCode(0), "");
    EXPECT_TRUE(dir.entries().empty());
}

TEST(CheckWritable, RefusesEmptyNamesFoldersAndSpecialFiles) {
    TempDir dir;
    auto message = [](const std::string& path) {
        try {
            check_writable(path);
        } catch (const OutputError& e) {
            return std::string(e.what());
        }
        return std::string("accepted");
    };
    EXPECT_EQ(message(""), "cannot write an output with an empty name");
    fs::create_directories(dir.file("x.png"));
    EXPECT_EQ(message(dir.file("x.png")),
              "cannot write " + dir.file("x.png") + ": is a folder");
    EXPECT_EQ(message("/dev/null"),
              "cannot write /dev/null: not a regular file (a device, FIFO or socket)");
    ASSERT_EQ(::mkfifo(dir.file("fifo.exr").c_str(), 0600), 0);
    EXPECT_NE(message(dir.file("fifo.exr")).find("not a regular file"),
              std::string::npos);
    fs::create_symlink("/dev/null", dir.file("link.exr"));  // followed
    EXPECT_NE(message(dir.file("link.exr")).find("not a regular file"),
              std::string::npos);
    dir.write("old.exr", "x");
    EXPECT_EQ(message(dir.file("old.exr")), "accepted");  // a regular file is replaced
}

TEST(Writers, AFullFileSystemIsNamedAndLeavesNothing) {
    test::SmallFileSystem small(64 * 1024);
    if (!small.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root)";
    const TempDir& dir = small.dir();
    const std::string exr = dir.file("x.exr"), dump = dir.file("x.photons.ply");
    dir.write("x.exr", "previous");
    for (const auto& [path, write] :
         std::vector<std::pair<std::string, std::function<void()>>>{
             {exr, [&] { write_exr(exr, random_frame(64, 64, 3)); }},
             {dump,
              [&] { write_photon_dump(dump, std::vector<abi::Photon>(4096), {}); }}}) {
        try {
            write();
            ADD_FAILURE() << "no error for " << path;
        } catch (const OutputError& e) {
            EXPECT_EQ(std::string(e.what()),
                      "cannot write " + path + ": no space left on device");
        }
    }
    EXPECT_EQ(dir.entries(), std::set<std::string>{"x.exr"});
    EXPECT_EQ(read_file(exr), "previous");
}

TEST(Writers, MissingFolderThrowsAndLeavesNothing) {
    TempDir dir;
    const std::string missing = dir.file("nope");
    const Frame f = random_frame(2, 2, 9);
    auto expect_fails = [&](const std::function<void()>& write, const std::string& path) {
        try {
            write();
            ADD_FAILURE() << "no OutputError for " << path;
        } catch (const OutputError& e) {
            std::string msg = e.what();
            EXPECT_NE(msg.find(path), std::string::npos) << msg;
            EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
        }
    };
    const std::string exr = missing + "/x.exr", png = missing + "/x.png",
                      json = missing + "/x.stats.json", dump = missing + "/x.photons.ply";
    expect_fails([&] { write_exr(exr, f); }, exr);
    expect_fails([&] { write_png_preview(png, f, 0.0f); }, png);
    expect_fails([&] { write_json(json, {{"a", 1}}); }, json);
    expect_fails([&] { write_photon_dump(dump, {}, {}); }, dump);
    EXPECT_FALSE(fs::exists(missing));
    EXPECT_TRUE(dir.entries().empty());
}

TEST(CheckWritable, RejectsMissingFolderAndFileParent) {
    TempDir dir;
    EXPECT_THROW(check_writable(dir.file("nope/x.exr")), OutputError);
    const std::string regular = dir.file("plain");
    { std::ofstream(regular) << "x"; }
    try {
        check_writable(regular + "/x.exr");
        ADD_FAILURE() << "a regular file accepted as a folder";
    } catch (const OutputError& e) {
        EXPECT_NE(std::string(e.what()).find("cannot write to " + regular),
                  std::string::npos)
            << e.what();
    }
    EXPECT_THROW(check_writable(dir.file("")), OutputError);  // the path is a folder
    EXPECT_NO_THROW(check_writable(dir.file("ok.exr")));
    EXPECT_EQ(dir.entries(), std::set<std::string>{"plain"});  // the probe is gone
}

// ---- JSON ----

TEST(WriteJson, PrettyWithTrailingNewline) {
    TempDir dir;
    const std::string path = dir.file("s.stats.json");
    nlohmann::json j = {{"mode", "adaptive"}, {"image", {{"width", 3}, {"height", 2}}}};
    write_json(path, j);
    EXPECT_EQ(read_file(path),
              "{\n  \"image\": {\n    \"height\": 2,\n    \"width\": 3\n  },\n"
              "  \"mode\": \"adaptive\"\n}\n");
    EXPECT_EQ(nlohmann::json::parse(read_file(path)), j);
}

// ---- Photon dump ----

std::vector<abi::Photon> random_photons(size_t n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(-5.0f, 5.0f);
    std::vector<abi::Photon> out(n);
    for (abi::Photon& p : out) {
        p.position = {u(rng), u(rng), u(rng)};
        p.normal_oct = rng();
        p.power = {u(rng), u(rng), u(rng)};
        p.info = rng();
    }
    return out;
}

std::string ply_header(size_t nc, size_t ng) {
    return "ply\nformat binary_little_endian 1.0\n"
           "comment apm-engine photon dump (docs/OUTPUTS.md)\n"
           "comment caustic " +
           std::to_string(nc) + "\ncomment global " + std::to_string(ng) +
           "\nelement vertex " + std::to_string(nc + ng) +
           "\nproperty float x\nproperty float y\nproperty float z\n"
           "property uint normal_oct\nproperty float power_r\nproperty float power_g\n"
           "property float power_b\nproperty uint info\nend_header\n";
}

TEST(PhotonDump, RoundTrip) {
    TempDir dir;
    const std::string path = dir.file("x.photons.ply");
    for (auto [nc, ng] : {std::pair<size_t, size_t>{3, 1000}, {0, 5}, {0, 0}}) {
        const auto caustic = random_photons(nc, 1), global = random_photons(ng, 2);
        write_photon_dump(path, caustic, global);
        const std::string bytes = read_file(path);
        const std::string header = ply_header(nc, ng);
        ASSERT_EQ(bytes.size(), header.size() + 32 * (nc + ng));
        EXPECT_EQ(bytes.substr(0, header.size()), header);
        // The body is the records, caustic first, little-endian: x of the first vertex.
        if (nc) {
            float x;
            std::memcpy(&x, bytes.data() + header.size(), 4);
            EXPECT_EQ(x, caustic[0].position.x);
        }
        std::vector<abi::Photon> c2, g2;
        read_photon_dump(path, c2, g2);
        ASSERT_EQ(c2.size(), nc);
        ASSERT_EQ(g2.size(), ng);
        // memcmp takes no null pointer, even for zero bytes (an empty vector's data()).
        if (nc) EXPECT_EQ(std::memcmp(c2.data(), caustic.data(), nc * 32), 0);
        if (ng) EXPECT_EQ(std::memcmp(g2.data(), global.data(), ng * 32), 0);
    }
    EXPECT_EQ(dir.entries(), std::set<std::string>{"x.photons.ply"});
}

TEST(PhotonDump, RejectsTruncatedExtendedAndForeignFiles) {
    TempDir dir;
    const std::string good = dir.file("good.photons.ply");
    write_photon_dump(good, random_photons(4, 3), random_photons(6, 4));
    const std::string bytes = read_file(good);
    const size_t head = ply_header(4, 6).size();
    auto rejects = [&](const std::string& content, const char* what) {
        const std::string path = dir.file("bad.photons.ply");
        std::ofstream(path, std::ios::binary) << content;
        std::vector<abi::Photon> c = random_photons(1, 5), g;
        const std::vector<abi::Photon> before = c;
        EXPECT_THROW(read_photon_dump(path, c, g), OutputError) << what;
        // The outputs are untouched on failure.
        ASSERT_EQ(c.size(), 1u) << what;
        EXPECT_EQ(std::memcmp(c.data(), before.data(), 32), 0) << what;
    };
    rejects(bytes.substr(0, bytes.size() - 1), "one byte short");
    rejects(bytes.substr(0, bytes.size() - 32), "one record short");
    rejects(bytes.substr(0, head - 1), "truncated header");
    rejects("", "empty");
    rejects(bytes + std::string(32, '\0'), "an extra record");
    auto replaced = [&](const std::string& from, const std::string& to) {
        std::string b = bytes;
        b.replace(b.find(from), from.size(), to);
        return b;
    };
    rejects(replaced("binary_little_endian", "binary_big_endian___"), "big-endian");
    rejects(replaced("comment global 6", "comment global 7"), "counts disagree");
    rejects(replaced("comment caustic 4\n", ""), "no caustic count");
    rejects(replaced("property uint info", "property int  info"), "another property");
    rejects(replaced("ply\n", "plx\n"), "not a PLY");
    rejects(std::string("ply\n") + std::string(2000, 'x'), "no end_header");
    std::vector<abi::Photon> c, g;
    EXPECT_THROW(read_photon_dump(dir.file("absent.photons.ply"), c, g), OutputError);
    EXPECT_NO_THROW(read_photon_dump(good, c, g));
    EXPECT_EQ(c.size(), 4u);
    EXPECT_EQ(g.size(), 6u);
}

}  // namespace
}  // namespace apm
