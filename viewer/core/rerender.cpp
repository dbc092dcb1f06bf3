// Re-render knobs, overrides and the worker-thread job (see rerender.h).
#include "viewer/core/rerender.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <stdexcept>

#include "engine/job/render_job.h"
#include "engine/render/cancel.h"

namespace apm::viewer {

namespace {

double now_s() {
    return std::chrono::duration<double>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
}

void flatten(const nlohmann::json& j, const std::string& prefix,
             std::vector<Override>& out) {
    if (j.is_object() && !j.empty()) {
        for (auto it = j.begin(); it != j.end(); ++it)
            flatten(it.value(), prefix.empty() ? it.key() : prefix + "." + it.key(), out);
        return;
    }
    // Scalars and lists (camera vectors) are one YAML value each; JSON is valid
    // flow-style YAML.
    if (!prefix.empty()) out.push_back({prefix, j.dump()});
}

// A knob's value from its settings JSON; nullopt when the JSON is not one.
std::optional<int> knob_value(const Knob& k, const nlohmann::json& j) {
    switch (k.kind) {
        case Knob::Kind::Int:
            if (j.is_number()) return j.get<int>();
            break;
        case Knob::Kind::Bool:
            if (j.is_boolean()) return j.get<bool>() ? 1 : 0;
            break;
        case Knob::Kind::Choice: {
            // Choices are YAML scalars: "conventional", or "2" for a number.
            std::string text = j.is_string() ? j.get<std::string>() : j.dump();
            auto it = std::find(k.choices.begin(), k.choices.end(), text);
            if (it != k.choices.end()) return static_cast<int>(it - k.choices.begin());
            break;
        }
    }
    return std::nullopt;
}

}  // namespace

const std::vector<Knob>& rerender_knobs() {
    using K = Knob::Kind;
    // The settings of docs/SCENE_FORMAT.md a re-render most often changes; a new one
    // is one more line here.
    static const std::vector<Knob> knobs = {
        {"mode",
         "Method",
         "mode",
         "adaptive (refine where predictions disagree) or conventional (everywhere)",
         K::Choice,
         0,
         0,
         {"adaptive", "conventional"}},
        {"adaptive.photons",
         "Adaptive stages",
         "photon tracing",
         "step 1: adaptive photon emission (off: photons.* budgets, uniform)",
         K::Bool,
         0,
         0,
         {}},
        {"adaptive.light",
         "Adaptive stages",
         "area-light sampling",
         "m light samples only where shade/shadow/highlight predictions disagree",
         K::Bool,
         0,
         0,
         {}},
        {"adaptive.aa",
         "Adaptive stages",
         "anti-aliasing",
         "n x n sub-samples only where the classification prediction disagrees",
         K::Bool,
         0,
         0,
         {}},
        {"adaptive.aa_midpoints",
         "Adaptive stages",
         "AA edge midpoints",
         "also predict at the pixel's 4 edge midpoints",
         K::Bool,
         0,
         0,
         {}},
        {"adaptive.order",
         "Adaptive stages",
         "prediction order",
         "Taylor order of every prediction",
         K::Choice,
         0,
         0,
         {"1", "2"}},
        {"adaptive.caustic",
         "Adaptive photons",
         "coarse caustic",
         "coarse caustic photon budget (cells before refinement)",
         K::Int,
         0,
         200000,
         {}},
        {"adaptive.global",
         "Adaptive photons",
         "coarse global",
         "coarse global photon budget",
         K::Int,
         0,
         2000000,
         {}},
        {"adaptive.split",
         "Adaptive photons",
         "split",
         "a disagreeing cell splits into split x split",
         K::Int,
         2,
         8,
         {}},
        {"adaptive.max_depth",
         "Adaptive photons",
         "max depth",
         "subdivision levels at most",
         K::Int,
         0,
         10,
         {}},
        {"photons.caustic",
         "Photons",
         "caustic",
         "caustic photons emitted (conventional, or adaptive.photons off)",
         K::Int,
         0,
         500000,
         {}},
        {"photons.global",
         "Photons",
         "global",
         "global photons emitted (conventional, or adaptive.photons off)",
         K::Int,
         0,
         2000000,
         {}},
        {"photons.k",
         "Photons",
         "k",
         "nearest photons per radiance estimate",
         K::Int,
         1,
         500,
         {}},
        {"sampling.aa",
         "Sampling",
         "aa (n)",
         "n x n sub-samples in a supersampled pixel",
         K::Int,
         1,
         8,
         {}},
        {"sampling.light_samples",
         "Sampling",
         "light samples (m)",
         "stratified area-light samples when oversampled (a perfect square)",
         K::Int,
         1,
         256,
         {}},
        {"image.width", "Image", "width", "pixels across", K::Int, 1, 2048, {}},
        {"image.height", "Image", "height", "pixels down", K::Int, 1, 2048, {}},
    };
    return knobs;
}

std::vector<int> knob_values(const nlohmann::json* settings) {
    std::vector<int> out;
    for (const auto& k : rerender_knobs()) {
        const nlohmann::json* j = settings ? json_at(*settings, k.key) : nullptr;
        std::optional<int> v = j ? knob_value(k, *j) : std::nullopt;
        if (!v) v = knob_value(k, *json_at(default_settings(), k.key));
        out.push_back(v.value_or(0));
    }
    return out;
}

std::string knob_yaml(const Knob& k, int value) {
    switch (k.kind) {
        case Knob::Kind::Int:
            return std::to_string(value);
        case Knob::Kind::Bool:
            return value ? "true" : "false";
        case Knob::Kind::Choice:
            return k.choices.at(std::clamp<size_t>(value, 0, k.choices.size() - 1));
    }
    return {};
}

bool set_knob(std::vector<int>& values, const std::string& key, const std::string& text) {
    const auto& knobs = rerender_knobs();
    for (size_t i = 0; i < knobs.size(); ++i) {
        const Knob& k = knobs[i];
        if (k.key != key) continue;
        if (values.size() != knobs.size()) values = knob_values(nullptr);
        auto bad = [&] {
            return std::invalid_argument(
                fmt::format("{}={}: not a value of {}", key, text, key));
        };
        switch (k.kind) {
            case Knob::Kind::Int: {
                size_t used = 0;
                int v = 0;
                try {
                    v = std::stoi(text, &used);
                } catch (const std::exception&) {
                    throw bad();
                }
                if (used != text.size()) throw bad();
                values[i] = v;
                break;
            }
            case Knob::Kind::Bool:
                if (text != "true" && text != "false") throw bad();
                values[i] = text == "true";
                break;
            case Knob::Kind::Choice: {
                auto it = std::find(k.choices.begin(), k.choices.end(), text);
                if (it == k.choices.end()) throw bad();
                values[i] = static_cast<int>(it - k.choices.begin());
                break;
            }
        }
        return true;
    }
    return false;
}

std::vector<Override> rerender_overrides(const nlohmann::json* base_settings,
                                         const std::vector<int>& values) {
    const auto& knobs = rerender_knobs();
    std::vector<Override> out;
    if (base_settings) {
        std::vector<Override> all;
        flatten(*base_settings, "", all);
        for (auto& o : all)
            if (std::none_of(knobs.begin(), knobs.end(),
                             [&](const Knob& k) { return k.key == o.path; }))
                out.push_back(std::move(o));
    }
    for (size_t i = 0; i < knobs.size() && i < values.size(); ++i)
        out.push_back({knobs[i].key, knob_yaml(knobs[i], values[i])});
    return out;
}

// ---- The job ----

RenderJob::~RenderJob() {
    cancel_ = true;
    if (thread_.joinable()) thread_.join();
}

bool RenderJob::start(RenderRequest request) {
    if (running_) return false;
    if (thread_.joinable()) thread_.join();  // the previous, finished render
    {
        std::lock_guard lock(mutex_);
        stage_ = "loading scene";
        error_.clear();
        result_.reset();
    }
    cancel_ = false;
    finished_ = false;
    progress_ = 0;
    started_ = now_s();
    ended_ = 0;
    running_ = true;
    thread_ = std::thread(&RenderJob::run, this, std::move(request));
    return true;
}

void RenderJob::run(RenderRequest req) {
    std::string error;
    std::optional<RenderData> data;
    try {
        Scene scene = load_scene(req.scene_path, req.overrides);
        if (cancel_) throw Interrupted();
        if (!cl_) {
            {
                std::lock_guard lock(mutex_);
                stage_ = "opening OpenCL";
            }
            cl_ = std::make_unique<ClContext>();
        }
        JobSettings settings;
        settings.threads = req.threads;
        JobHooks hooks;
        hooks.progress = [this](double f, const char* stage) {
            if (cancel_) throw Interrupted();
            if (f >= 0) progress_ = f;  // < 0: a stage of unknown length
            std::lock_guard lock(mutex_);
            stage_ = stage;
        };
        // The command line's path (the resource check included), writing nothing.
        RenderResult r = run_render_job(scene, settings, nullptr, hooks, cl_.get());
        data = render_data_from_result(std::move(r), req.label, req.scene_path);
    } catch (const Interrupted&) {
        error = "cancelled";
    } catch (const SceneError& e) {
        error = std::string("scene: ") + e.what();
    } catch (const ClError& e) {
        error = std::string("OpenCL: ") + e.what();
    } catch (const cl::Error& e) {
        error = fmt::format("OpenCL call {} failed ({})", e.what(), e.err());
    } catch (const std::exception& e) {
        error = e.what();
    }
    {
        std::lock_guard lock(mutex_);
        error_ = error;
        result_ = std::move(data);
        stage_ = error.empty() ? "done" : "failed";
    }
    if (error.empty()) progress_ = 1;
    ended_ = now_s();
    finished_ = true;
    running_ = false;
}

std::string RenderJob::stage() const {
    std::lock_guard lock(mutex_);
    return stage_;
}

std::string RenderJob::error() const {
    std::lock_guard lock(mutex_);
    return error_;
}

double RenderJob::elapsed_s() const {
    if (started_ == 0) return 0;
    return (ended_ > 0 ? ended_.load() : now_s()) - started_;
}

std::optional<RenderData> RenderJob::take_result() {
    std::lock_guard lock(mutex_);
    finished_ = false;
    std::optional<RenderData> r = std::move(result_);
    result_.reset();
    return r;
}

}  // namespace apm::viewer
