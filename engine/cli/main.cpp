// apm-engine: the command line (README.md, "Usage"). Every failure ends in one
// "error: ..." line on stderr and a non-zero exit, with nothing half-written and the
// previous outputs as they were (docs/OUTPUTS.md, "Writing is atomic").
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "engine/cl/cl_context.h"
#include "engine/cli/progress.h"
#include "engine/cli/signals.h"
#include "engine/cli/version.h"
#include "engine/job/render_job.h"
#include "engine/log/logging.h"
#include "engine/output/writers.h"
#include "engine/render/cancel.h"
#include "engine/render/compile.h"
#include "engine/render/render_plan.h"
#include "engine/render/resource_plan.h"
#include "engine/scene/mitsuba_xml.h"
#include "engine/scene/scene.h"

namespace {

struct CommonArgs {
    std::string scene;
    std::vector<std::string> sets;
    std::string mode;
    int seed = -1;
    uint64_t max_memory = 0;  // bytes; 0: the memory available
    std::string device;       // --device: empty = APM_DEVICE, else the first CPU device
};

apm::Scene load(const CommonArgs& a, std::vector<apm::Override> overrides = {}) {
    for (const auto& s : a.sets) overrides.push_back(apm::parse_override(s));
    if (!a.mode.empty()) overrides.push_back({"mode", a.mode});
    if (a.seed >= 0) overrides.push_back({"seed", std::to_string(a.seed)});
    return apm::load_scene(a.scene, overrides);
}

// What `render` writes (docs/OUTPUTS.md): the images named by -o, and beside the
// first of them its stats and, on request, its photons.
using OutputArgs = apm::OutputSpec;

// Progressive rendering on the command line (docs/OUTPUTS.md, "Progressive renders").
struct ProgressiveArgs {
    int passes = 0;    // --passes: overrides progressive.passes
    double time = -1;  // --time: overrides progressive.time
    int checkpoint_every = 0;
    double target_relmse = 0;
    std::string reference;  // --reference R.exr for --target-relmse
};

int cmd_render(const CommonArgs& a, const OutputArgs& o, const ProgressiveArgs& p,
               bool quiet, int threads) {
    // Made first, so that its spans include the scene's loading (docs/OUTPUTS.md).
    std::unique_ptr<apm::Profile> profile;
    if (o.profile) profile = std::make_unique<apm::Profile>();
    // Every output name is checked before the scene is even read.
    const apm::OutputWriter writer(o);
    const apm::StageTimer scene_load(profile.get(), "scene_load");
    apm::Scene scene =
        load(a, apm::progressive_overrides(p.passes, p.time, p.target_relmse));
    scene_load.stop();
    apm::cli::ProgressLine bar(!quiet && isatty(STDERR_FILENO));
    apm::JobHooks hooks;
    hooks.progress = [&](double f, const char* stage) {
        apm::cli::throw_if_interrupted();
        bar.update(f, stage);
    };
    hooks.stage = [&](const char* stage) { bar.update(-1, stage); };
    hooks.planned = [&](const apm::ResourceEstimate& need) {
        bar.set_work(apm::stage_costs(need.work));
    };
    hooks.check = apm::cli::throw_if_interrupted;
    hooks.passes = [&](const apm::PassStatus& status) { bar.set_passes(status); };
    const apm::JobSettings settings{threads,
                                    a.max_memory,
                                    a.device,
                                    {p.checkpoint_every, p.target_relmse, p.reference},
                                    profile.get()};
    apm::RenderResult r = apm::run_render_job(scene, settings, &writer, hooks);
    bar.clear();
    const auto& s = r.stats;
    if (r.interrupted) {
        spdlog::warn("interrupted: wrote the mean of the {} complete passes",
                     s["progressive"]["passes"].get<int>());
        return apm::cli::interrupted_exit_code();
    }
    for (const auto& [stage, seconds] : s["time_s"].items())
        spdlog::debug("time {:<12} {:.3f} s", stage, seconds.get<double>());
    spdlog::info(
        "{} ({}): {} x {} px, photons stored caustic {} / global {}, {:.2f} s -> {}",
        s["mode"].get<std::string>(), s["device"].get<std::string>(), scene.width,
        scene.height, s["photons"]["caustic"]["stored"].get<long long>(),
        s["photons"]["global"]["stored"].get<long long>(),
        s["time_s"]["total"].get<double>(), fmt::join(writer.files(), ", "));
    return 0;
}

void print_devices() {
    const std::vector<apm::DeviceInfo> devices = apm::list_devices();
    if (devices.empty())
        throw apm::ClError(
            "no OpenCL platform found (install pocl-opencl-icd: scripts/setup.sh does)");
    std::cout << "index  type         compute units  memory      platform / device\n";
    for (const auto& d : devices)
        std::cout << fmt::format(
            "{:<6} {:<12} {:<14} {:<11} {}  ({})\n", d.index, d.type, d.compute_units,
            fmt::format("{:.1f} GiB", d.global_memory / 1073741824.0), d.description(),
            d.version);
}

int cmd_info(const CommonArgs& a, bool devices) {
    if (devices) print_devices();
    if (a.scene.empty()) return 0;
    apm::Scene scene = load(a);
    apm::ClContext cl(a.device);  // a bad choice fails before anything is printed
    apm::CompiledScene cs = apm::compile_scene(scene);
    std::cout << fmt::format("scene      {}\n", scene.path);
    std::cout << fmt::format("image      {} x {}\n", scene.width, scene.height);
    std::cout << fmt::format("materials  {}\n", scene.materials.size());
    std::cout << fmt::format(
        "shapes     {} objects: {} spheres, {} quads (boxes included), {} triangles\n",
        scene.objects.size(), scene.spheres.size(), scene.quads.size(),
        scene.triangles.size());
    std::cout << fmt::format("lights     {} area, {} point\n", scene.area_lights.size(),
                             scene.point_lights.size());
    std::cout << fmt::format("bvh        {} nodes, depth {}, {} primitives\n",
                             cs.bvh.nodes.size(), cs.bvh.depth, cs.prims.size());
    std::cout << fmt::format("caustic    {} specular targets\n",
                             cs.caustic_targets.size());
    std::cout << "settings   " << scene.settings.dump(2) << "\n";
    for (apm::Mode m : {apm::Mode::Adaptive, apm::Mode::Conventional}) {
        apm::Scene other = scene;
        other.mode = m;
        const apm::EmissionSettings e = apm::make_plan(other).emission;
        std::cout << fmt::format("budget     {:<12} caustic {} / global {} {}{}\n",
                                 apm::to_string(m), e.caustic, e.global,
                                 e.refine ? "coarse cells, refined" : "photons",
                                 m == scene.mode ? "  (this render)" : "");
    }
    apm::Scene reference = scene;
    reference.mode = apm::Mode::Reference;
    const apm::PathSettings path = apm::make_plan(reference).path;
    std::cout << fmt::format("budget     {:<12} {} paths per pixel, max depth {}{}\n",
                             "reference", path.spp, path.max_depth,
                             scene.mode == apm::Mode::Reference ? "  (this render)" : "");
    const apm::RenderPlan plan = apm::make_plan(scene);
    for (const auto& w : plan.warnings) spdlog::warn("{}", w);
    std::cout << "plan       " << plan.to_json().dump(2) << "\n";
    const apm::ResourceEstimate need = apm::estimate_resources(plan, scene);
    std::cout << apm::describe(need);
    if (auto slow = apm::work_warning(need, plan))
        std::cout << "slow       " << *slow << "\n";
    const double limit =
        a.max_memory ? double(a.max_memory) : apm::available_memory_bytes();
    const auto refusal = apm::memory_refusal(need, limit, a.max_memory != 0);
    std::cout << fmt::format("limit      {} ({}): {}\n", apm::format_bytes(limit),
                             a.max_memory ? "--max-memory" : "available",
                             refusal ? "render would refuse: " + *refusal : "fits");
    std::cout << fmt::format("opencl     device {}: {}\n", cl.info().index,
                             cl.description());
    return 0;
}

// A CLI11 check from an engine function that throws std::invalid_argument with the
// message for a bad value (the engine's own validation, so the messages are its).
template <class Check>
CLI::Validator checked_by(Check check, const char* name) {
    return CLI::Validator(
        [check](std::string& value) {
            try {
                check(value);
                return std::string();
            } catch (const std::invalid_argument& e) {
                return std::string(e.what());
            }
        },
        name);
}

// The largest --threads accepted: PoCL's pthread scheduler aborts far above the core
// counts of real machines.
constexpr int kMaxThreads = 1024;

constexpr const char* kUsage =
    "usage: apm-engine render SCENE.yaml [-o OUT.exr|OUT.png|OUT.jpg] [--layers LIST]\n"
    "                         [--no-stats] [--dump-photons] [--profile[=FILE]] [--mode "
    "adaptive|conventional|reference]\n"
    "                         [--device cpu|gpu|accelerator|INDEX]\n"
    "       apm-engine info SCENE.yaml [--devices] | info --devices\n"
    "       apm-engine convert SCENE.xml [-o OUT.yaml]\n"
    "       apm-engine --version | --help";

}  // namespace

// Exit codes (README.md, "Exit codes"): 0 success, 1 a failed render (bad scene,
// output or device: one "error:" line), 2 a bad command line, 130 and 143 a render
// stopped by SIGINT and SIGTERM ("error: interrupted").
int main(int argc, char** argv) {
    apm::log::init_logging("info");
    if (argc < 2) {
        spdlog::error("a subcommand is required\n{}", kUsage);
        return 2;
    }
    const std::string first = argv[1];
    if (!first.empty() && first[0] != '-' && first != "render" && first != "info" &&
        first != "convert") {
        spdlog::error(
            "unknown subcommand '{}': expected render, info or convert (apm-engine "
            "--help)",
            first);
        return 2;
    }

    CLI::App app{
        "apm-engine: adaptive photon mapping with automatic differentiation.\n"
        "Renders a YAML scene (docs/SCENE_FORMAT.md) with OpenCL kernels on PoCL."};
    app.require_subcommand(0, 1);
    app.fallthrough();  // -v, --log-level and --quiet may follow the subcommand
    CommonArgs args;
    bool quiet = false, verbose = false, version = false;
    std::string log_level = "info";
    int threads = 0;
    app.add_flag("--version", version,
                 "Print the version, the OpenCL device and the library versions");
    app.add_flag("--quiet", quiet,
                 "No progress line or summary: warnings and errors only");
    app.add_flag("-v,--verbose", verbose, "Debug messages (the stage times, ...)");
    app.add_option("--log-level", log_level,
                   "trace | debug | info | warning | error | off")
        ->check(CLI::IsMember({"trace", "debug", "info", "warning", "error", "off"}));

    auto add_common = [&](CLI::App* c) {
        c->add_option("scene", args.scene, "Scene file (YAML)");
        c->add_option("--set", args.sets,
                      "Override a scene key by its dotted path, e.g. image.width=150 "
                      "(repeatable)");
        c->add_option("--mode", args.mode,
                      "adaptive | conventional | reference (overrides 'mode')")
            ->check(CLI::IsMember({"adaptive", "conventional", "reference"}));
        c->add_option("--seed", args.seed, "Random seed (overrides 'seed')")
            ->check(CLI::NonNegativeNumber);
        c->add_option(
             "--max-memory", args.max_memory,
             "Refuse a render whose estimated peak memory exceeds this (512M, 2G; "
             "default: the memory available)")
            ->transform(CLI::AsSizeValue(false));
        c->add_option(
             "--device", args.device,
             fmt::format("OpenCL device: cpu | gpu | accelerator | INDEX (apm-engine "
                         "info --devices lists them; default ${}, else the first "
                         "CPU device)",
                         apm::kDeviceEnv))
            ->check(checked_by([](const std::string& v) { apm::check_device_spec(v); },
                               "DEVICE"));
    };
    OutputArgs outputs;
    CLI::App* render = app.add_subcommand("render",
                                          "Render SCENE to -o OUT.exr (or .png, .jpg) "
                                          "and OUT.stats.json (docs/OUTPUTS.md)");
    add_common(render);
    render
        ->add_option("-o,--output", outputs.images,
                     "Output image: .exr (the --layers), .png or .jpg (tone-mapped "
                     "beauty); repeat for several formats from one render (default "
                     "out/render.exr)")
        ->allow_extra_args(false);  // one name per -o: a scene after it stays the scene
    render
        ->add_option("--layers", outputs.layers,
                     "EXR layers: all | beauty | refine | a comma-separated list of "
                     "layer names (default all)")
        ->check(checked_by([](const std::string& v) { apm::select_layers(v); }, "LIST"));
    render->add_flag("--stats,!--no-stats", outputs.stats,
                     "Write OUT.stats.json beside the first image (default on)");
    ProgressiveArgs progressive;
    auto* passes = render->add_option(
        "--passes", progressive.passes,
        "Progressive: average N passes with shrinking radii (progressive.passes)");
    passes->check(CLI::Range(1, 1000000));
    render
        ->add_option("--time", progressive.time,
                     "Progressive: stop after the pass that crosses SECONDS "
                     "(progressive.time)")
        ->check(CLI::Range(0.0, 1e7))
        ->excludes(passes);
    render
        ->add_option(
            "--checkpoint-every", progressive.checkpoint_every,
            "Progressive: rewrite the outputs with the running mean every K passes")
        ->check(CLI::Range(1, 1000000));
    auto* reference = render->add_option(
        "--reference", progressive.reference,
        "Progressive: the reference image of --target-relmse (EXR, same size)");
    render
        ->add_option("--target-relmse", progressive.target_relmse,
                     "Progressive: stop once relMSE against --reference is below E")
        ->check(CLI::PositiveNumber)
        ->needs(reference);
    reference->needs("--target-relmse");
    render->add_flag("--dump-photons", outputs.dump_photons,
                     "Also write the stored photons to OUT.photons.ply (for the viewer's "
                     "edge-photon overlay)");
    // A flag that takes a value only as --profile=FILE, so that a scene after it stays
    // the scene.
    CLI::Option* profile = render->add_flag(
        "--profile{}", outputs.profile_file,
        "Also write a Chrome trace of the stages and kernel launches to FILE "
        "(default OUT.profile.json) and the stats' \"profile\" "
        "(docs/OUTPUTS.md)");
    render
        ->add_option("--threads", threads,
                     fmt::format("Host and OpenCL threads, 0 = all cores (at most {})",
                                 kMaxThreads))
        ->check(CLI::Range(0, kMaxThreads));
    CLI::App* info = app.add_subcommand(
        "info", "Print the validated scene, the render plan and the OpenCL device");
    add_common(info);
    bool list_devices = false;
    info->add_flag("--devices", list_devices,
                   "List the OpenCL devices (SCENE is then optional)");

    // convert: a Mitsuba 3 XML scene as the equivalent YAML scene file.
    CLI::App* convert = app.add_subcommand(
        "convert",
        "Write a Mitsuba 3 XML scene as a YAML scene file (docs/SCENE_FORMAT.md)");
    std::string convert_in, convert_out;
    convert->add_option("scene", convert_in, "The Mitsuba 3 XML scene")->required();
    convert->add_option("-o,--output", convert_out, "The YAML file (default: stdout)");

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        spdlog::error("{}", e.what());
        return 2;
    }
    apm::log::init_logging(verbose                        ? "debug"
                           : quiet && log_level == "info" ? "warning"
                                                          : log_level);
    if (version) {
        std::cout << apm::cli::version_text();
        return 0;
    }
    if (convert->parsed()) {
        try {
            const std::string yaml = apm::convert_mitsuba_file(
                convert_in, convert_out.empty() ? "." : convert_out);
            if (convert_out.empty()) {
                std::cout << yaml;
                return 0;
            }
            std::ofstream out(convert_out, std::ios::binary);
            if (!(out << yaml) || !out.flush()) {
                spdlog::error("{}: cannot be written", convert_out);
                return 1;
            }
            return 0;
        } catch (const apm::SceneError& e) {
            spdlog::error("{}", e.what());
            return 1;
        }
    }
    if (!render->parsed() && !info->parsed()) {
        spdlog::error("a subcommand is required\n{}", kUsage);
        return 2;
    }
    if (args.scene.empty() && !(info->parsed() && list_devices)) {
        spdlog::error("scene is required\n{}", kUsage);
        return 2;
    }
    outputs.profile = profile->count() > 0;
    if (threads > 0)  // PoCL reads this when the platform is first opened
        setenv("POCL_MAX_PTHREAD_COUNT", std::to_string(threads).c_str(), 1);
    try {
        if (render->parsed()) {
            apm::cli::install_signal_handlers();
            return cmd_render(args, outputs, progressive, quiet, threads);
        }
        return cmd_info(args, list_devices);
    } catch (const apm::Interrupted& e) {
        spdlog::error("{}", e.what());
        return apm::cli::interrupted_exit_code();
    } catch (const apm::SceneError& e) {
        spdlog::error("{}", e.what());
    } catch (const apm::OutputError& e) {
        spdlog::error("{}", e.what());
    } catch (const apm::ClError& e) {
        spdlog::error("OpenCL: {}", e.what());
    } catch (const cl::Error& e) {
        spdlog::error("OpenCL call {} failed ({})", e.what(), e.err());
    } catch (const std::exception& e) {
        spdlog::error("{}", e.what());
    }
    return 1;
}
