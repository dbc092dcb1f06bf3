#include "engine/job/render_job.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <chrono>
#include <exception>
#include <filesystem>
#include <future>
#include <memory>
#include <optional>

#include "engine/output/image_io.h"
#include "engine/output/metrics.h"
#include "engine/output/output_set.h"
#include "engine/render/render_plan.h"
#include "engine/render/renderer.h"

namespace apm {

namespace {

// Like `mkdir -p`: a missing output folder is created (before any work is done).
void prepare_folder(const std::string& path) {
    std::filesystem::path dir = std::filesystem::path(path).parent_path();
    std::error_code ec;
    if (!dir.empty() && !std::filesystem::is_directory(dir) &&
        !std::filesystem::create_directories(dir, ec))
        throw OutputError(fmt::format("cannot create folder {}: {}", dir.string(),
                                      ec ? ec.message() : "a file is in the way"));
    check_writable(path);
}

// One output set's files, in the order of their renames (the stats last).
struct Set {
    OutputSet files;
    std::vector<const AtomicFile*> images;
    const AtomicFile* photons = nullptr;
    const AtomicFile* profile = nullptr;
    const AtomicFile* stats = nullptr;
};

// Throws OutputError when a name is given twice.
std::unique_ptr<Set> make_set(const OutputSpec& o, const OutputPaths& side,
                              const std::string& profile) {
    auto set = std::make_unique<Set>();
    for (const std::string& image : o.images)
        set->images.push_back(&set->files.add(image));
    if (o.dump_photons) set->photons = &set->files.add(side.photons);
    if (!profile.empty()) set->profile = &set->files.add(profile);
    if (o.stats) set->stats = &set->files.add(side.stats);
    return set;
}

// Runs every task, each but the first on a thread of its own, and waits for all of
// them; then rethrows the first exception, if any task threw.
void run_concurrently(const std::vector<std::function<void()>>& tasks) {
    std::vector<std::future<void>> others;
    for (size_t i = 1; i < tasks.size(); ++i)
        others.push_back(std::async(std::launch::async, tasks[i]));
    std::exception_ptr failed;
    try {
        if (!tasks.empty()) tasks.front()();
    } catch (...) {
        failed = std::current_exception();
    }
    for (auto& f : others) {
        try {
            f.get();
        } catch (...) {
            if (!failed) failed = std::current_exception();
        }
    }
    if (failed) std::rethrow_exception(failed);
}

}  // namespace

const char* engine_version() { return APM_VERSION; }

std::vector<Override> progressive_overrides(int passes, double time,
                                            double target_relmse) {
    std::vector<Override> out;
    const int n = passes > 0 ? passes : target_relmse > 0 && time < 0 ? 1000000 : 0;
    if (n > 0) out.push_back({"progressive.passes", std::to_string(n)});
    if (time >= 0) out.push_back({"progressive.time", fmt::format("{}", time)});
    return out;
}

OutputWriter::OutputWriter(OutputSpec spec) : spec_(std::move(spec)) {
    if (spec_.images.empty()) throw OutputError("no output image named");
    for (const std::string& image : spec_.images) {
        check_destination(image);
        formats_.push_back(image_format(image));
    }
    side_ = OutputPaths::from_image(spec_.images.front());
    files_ = spec_.images;
    if (spec_.stats) files_.push_back(side_.stats);
    if (spec_.dump_photons) files_.push_back(side_.photons);
    if (spec_.profile) {
        profile_ = spec_.profile_file.empty() ? side_.profile : spec_.profile_file;
        files_.push_back(profile_);
    }
    for (const std::string& f : files_) check_destination(f);
    layers_ = select_layers(spec_.layers);
}

int OutputWriter::prepare() const {
    int stale = 0;
    for (const std::string& f : files_) {
        prepare_folder(f);
        stale += remove_stale_temporaries(f);
    }
    make_set(spec_, side_, profile_);  // a name given twice fails here, before the render
    return stale;
}

void OutputWriter::write(const RenderResult& r, float exposure,
                         const std::function<void()>& check, Profile* profile) const {
    auto checkpoint = [&] {
        if (check) check();
    };
    auto t = std::chrono::steady_clock::now();
    std::unique_ptr<Set> set = make_set(spec_, side_, profile ? profile_ : std::string());
    ExrContents exr;
    exr.layers = layers_;
    exr.strings = {{"apm:version", engine_version()},
                   {"apm:settings", r.stats["settings"].dump()},
                   {"apm:plan", r.stats["plan"].dump()}};
    exr.camera = r.camera;
    checkpoint();
    if (!set->images.empty()) {
        // The image library (image_io.h), loaded by a command's first image, before any
        // file is written: where it cannot be, nothing is.
        const auto load = std::chrono::steady_clock::now();
        image_io();
        if (profile)
            profile->add_span("image_library", load, std::chrono::steady_clock::now());
    }
    // The images and the photon dump are independent files: written at once, the set
    // takes as long as its slowest file, not their sum.
    std::vector<std::function<void()>> writes;
    for (size_t i = 0; i < set->images.size(); ++i)
        writes.push_back([&, i] {
            if (formats_[i] == ImageFormat::exr)
                write_exr(*set->images[i], r.frame, exr);
            else
                write_preview(*set->images[i], formats_[i], r.frame, exposure);
        });
    if (set->photons)
        writes.push_back([&] {
            write_photon_dump(*set->photons, r.caustic_photons, r.global_photons);
        });
    run_concurrently(writes);
    checkpoint();
    nlohmann::json summary;
    if (profile) {
        // The output span ends here: the profile cannot time its own writing.
        profile->add_span("output", t, std::chrono::steady_clock::now());
        if (set->profile) write_json(*set->profile, profile->trace());
        summary = profile->summary();
    }
    if (set->stats) {
        nlohmann::json stats = r.stats;
        if (profile) stats["profile"] = summary;
        stats["outputs"] = set->files.manifest(
            std::filesystem::path(side_.stats).parent_path().string());
        double output_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
        stats["time_s"]["output"] = output_s;
        // A checkpoint's stats have no total yet: the time of its passes so far.
        stats["time_s"]["total"] = stats["time_s"].value("total", 0.0) + output_s;
        write_json(*set->stats, stats);
    }
    checkpoint();
    set->files.commit();  // from here on a signal changes nothing: the new set is whole
}

ResourceEstimate check_resources(const Scene& scene, uint64_t max_memory) {
    const RenderPlan plan = make_plan(scene);
    ResourceEstimate need = estimate_resources(plan, scene);
    const double limit = max_memory ? double(max_memory) : available_memory_bytes();
    if (auto refusal = memory_refusal(need, limit, max_memory != 0))
        throw std::runtime_error(*refusal);
    if (auto slow = work_warning(need, plan)) spdlog::warn("{}", *slow);
    return need;
}

RenderResult run_render_job(const Scene& scene, const JobSettings& settings,
                            const OutputWriter* writer, const JobHooks& hooks,
                            ClContext* cl) {
    auto stage = [&](const char* name) {
        if (hooks.stage) hooks.stage(name);
    };
    const ProgressiveStops& p = settings.stops;
    std::optional<RgbImage> target;  // --target-relmse's reference
    if (!p.reference.empty()) {
        target = read_rgb(p.reference);
        if (target->width != scene.width || target->height != scene.height)
            throw OutputError(fmt::format("--reference {} is {} x {}, the render {} x {}",
                                          p.reference, target->width, target->height,
                                          scene.width, scene.height));
    }
    const ResourceEstimate need = check_resources(scene, settings.max_memory);
    if (writer) {
        if (int stale = writer->prepare(); stale > 0)
            spdlog::info("removed {} temporaries of an earlier render that was killed",
                         stale);
    }

    const RenderPlan plan = make_plan(scene, settings.threads);
    for (const auto& w : plan.warnings) spdlog::warn("{}", w);
    if (hooks.planned) hooks.planned(need);
    stage("device");
    std::unique_ptr<ClContext> own;
    if (!cl) {
        const StageTimer device(settings.profile, "device");
        cl = (own = std::make_unique<ClContext>(settings.device, settings.profile)).get();
        device.stop();
    }
    Profile* profile = cl->profile();
    if (hooks.check) hooks.check();
    PassCallback on_pass = [&](const RenderResult& mean, int passes) {
        if (writer && p.checkpoint_every > 0 && passes % p.checkpoint_every == 0) {
            stage("checkpoint");
            // Not interruptible: a signal now stops the next pass, and the mean of the
            // passes so far is written after it (the checkpoint is short).
            writer->write(mean, scene.output.exposure, {}, profile);
        }
        return target && relative_mse(mean.frame.beauty, target->rgb) < p.target_relmse;
    };
    RenderResult r = render(scene, plan, *cl, hooks.progress, on_pass, hooks.passes);
    stage("output");
    for (const auto& w : cap_warnings(r.stats)) spdlog::warn("{}", w);
    // An interrupted progressive render still writes the mean of its complete passes.
    if (writer)
        writer->write(r, scene.output.exposure,
                      r.interrupted ? std::function<void()>() : hooks.check, profile);
    return r;
}

}  // namespace apm
