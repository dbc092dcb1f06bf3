// apm._engine: load, render and write through the engine's one entry point
// (engine/job/render_job.h), in-process. python/apm/engine.py is the public API on top
// (docs/PYTHON.md); this file converts, releases the GIL and maps errors.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cstdlib>
#include <cstring>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/cl/cl_context.h"
#include "engine/job/render_job.h"
#include "engine/log/logging.h"
#include "engine/output/layers.h"
#include "engine/render/cancel.h"
#include "engine/render/pass_renderer.h"
#include "engine/scene/input_file.h"
#include "engine/scene/scene.h"

namespace py = pybind11;

namespace {

using Overrides = std::vector<std::pair<std::string, std::string>>;

// A loaded scene and how it was loaded, so that render() can add overrides (mode,
// seed, passes) and load it again through the same validation.
struct PyScene {
    std::string path;                 // a scene file, or
    std::optional<std::string> text;  // YAML text (a dict as JSON) named `path`
    Overrides overrides;
    apm::Scene scene;
};

apm::Scene load_from(const PyScene& s, const Overrides& extra) {
    std::vector<apm::Override> all;
    for (const auto& [k, v] : s.overrides) all.push_back({k, v});
    for (const auto& [k, v] : extra) all.push_back({k, v});
    return s.text ? apm::load_scene_from_string(*s.text, s.path, all)
                  : apm::load_scene(s.path, all);
}

// Raises apm.SceneError (python/apm/errors.py), which takes the location (file, line,
// column) apart from the loader's message.
[[noreturn]] void raise_scene_error(const apm::SceneError& e) {
    py::object cls = py::module_::import("apm.errors").attr("SceneError");
    py::object err = cls.attr("from_message")(std::string(e.what()));
    PyErr_SetObject(cls.ptr(), err.ptr());
    throw py::error_already_set();
}

template <class F>
auto scene_errors(F f) {
    try {
        return f();
    } catch (const apm::SceneError& e) {
        raise_scene_error(e);
    }
}

// One OpenCL context per device spec for the process: opening PoCL costs a second and
// its kernel builds are cached per context. A render holds its context's lock. Never
// freed: a context destroyed after PoCL's own exit handlers would crash the exit.
struct Device {
    std::unique_ptr<apm::ClContext> cl;
    std::mutex lock;
};
Device& device(const std::string& spec, int threads) {
    static std::mutex guard;
    static auto* devices = new std::map<std::string, std::unique_ptr<Device>>;
    std::lock_guard g(guard);
    auto& d = (*devices)[spec];
    if (!d) {
        // PoCL reads this when the platform is first opened (as the command line sets
        // it).
        if (threads > 0 && devices->size() == 1)
            setenv("POCL_MAX_PTHREAD_COUNT", std::to_string(threads).c_str(), 1);
        auto fresh = std::make_unique<Device>();
        fresh->cl = std::make_unique<apm::ClContext>(spec);
        d = std::move(fresh);
    }
    return *d;
}

// A render's result, shared by the arrays that view its layers.
struct PyRender {
    std::shared_ptr<const apm::RenderResult> result;
    float exposure = 0;        // the scene's, for PNG and JPEG previews
    std::string render_stats;  // a farmed-out pass (render_pass): the render's own stats
};

// A render as picklable state, for apm.distributed's workers: every layer, the stats,
// the camera and the radii; not the photons (the dump is the driver's business).
py::tuple render_state(const PyRender& r) {
    const apm::RenderResult& res = *r.result;
    py::list layers;
    for (const apm::FrameLayer& layer : apm::kFrameLayers) {
        const std::vector<float>& v = res.frame.*layer.data;
        layers.append(
            py::bytes(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float)));
    }
    return py::make_tuple(
        res.frame.width, res.frame.height, layers, res.stats.dump(),
        py::bytes(reinterpret_cast<const char*>(&res.camera), sizeof res.camera),
        res.caustic_radius, res.global_radius, res.interrupted, r.exposure,
        r.render_stats);
}

PyRender render_from_state(const py::tuple& t) {
    if (t.size() != 10) throw std::runtime_error("apm._engine.Render: bad pickle state");
    auto res = std::make_shared<apm::RenderResult>();
    res->frame.width = t[0].cast<int>();
    res->frame.height = t[1].cast<int>();
    const py::list layers = t[2];
    size_t i = 0;
    for (const apm::FrameLayer& layer : apm::kFrameLayers) {
        const std::string b = layers[i++].cast<std::string>();
        std::vector<float>& v = res->frame.*layer.data;
        v.resize(b.size() / sizeof(float));
        std::memcpy(v.data(), b.data(), v.size() * sizeof(float));
    }
    res->stats = nlohmann::json::parse(t[3].cast<std::string>());
    const std::string camera = t[4].cast<std::string>();
    if (camera.size() != sizeof res->camera)
        throw std::runtime_error("apm._engine.Render: bad camera in pickle state");
    std::memcpy(&res->camera, camera.data(), sizeof res->camera);
    res->caustic_radius = t[5].cast<float>();
    res->global_radius = t[6].cast<float>();
    res->interrupted = t[7].cast<bool>();
    return {std::move(res), t[8].cast<float>(), t[9].cast<std::string>()};
}

// The last PassRenderer of this process (apm.distributed's worker): a scene's passes
// reuse its BVH, buffers and kernels; another key (scene, overrides, device) replaces
// it.
struct PassCache {
    std::mutex lock;
    std::string key;
    std::unique_ptr<apm::PassRenderer> renderer;
};
PassCache& pass_cache() {
    static auto* cache = new PassCache;  // never freed, like the devices
    return *cache;
}

// A read-only buffer over one layer of a result (numpy.asarray makes it an array
// without a copy; the array keeps this, and so the result, alive).
struct LayerView {
    std::shared_ptr<const apm::RenderResult> owner;
    const float* data = nullptr;
    std::vector<py::ssize_t> shape;
};

LayerView layer_view(const PyRender& r, const std::string& name) {
    const apm::Frame& f = r.result->frame;
    for (const apm::FrameLayer& layer : apm::kFrameLayers) {
        if (name != layer.name) continue;
        const std::vector<float>& v = f.*layer.data;
        if (v.size() != size_t(f.width) * f.height * layer.channels)
            throw py::key_error("layer " + name + " was not rendered");
        LayerView view{r.result, v.data(), {f.height, f.width}};
        if (layer.channels > 1) view.shape.push_back(layer.channels);
        return view;
    }
    throw py::key_error("no layer " + name);
}

PyRender render(const PyScene& s, const Overrides& extra, int threads,
                const std::string& device_spec, py::object progress) {
    apm::Scene scene =
        extra.empty() ? s.scene : scene_errors([&] { return load_from(s, extra); });
    // The callback's exception (KeyboardInterrupt included): it cancels the render
    // through apm::Interrupted and is raised again once the engine has unwound.
    std::optional<py::error_already_set> error;
    auto point = [&](double f, const char* stage, bool call) {
        py::gil_scoped_acquire gil;
        try {
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();
            if (call && !progress.is_none()) {
                py::object fraction = py::none();  // a stage of unknown length
                if (f >= 0) fraction = py::float_(f);
                progress(fraction, stage);
            }
        } catch (py::error_already_set& e) {
            error = std::move(e);
            throw apm::Interrupted();
        }
    };
    apm::JobHooks hooks;
    hooks.progress = [&](double f, const char* stage) { point(f, stage, true); };
    hooks.check = [&] { point(-1, "", false); };
    apm::JobSettings settings;
    settings.threads = threads;
    auto result = std::make_shared<apm::RenderResult>();
    {
        py::gil_scoped_release release;
        try {
            Device& d = device(device_spec, threads);
            std::lock_guard lock(d.lock);
            *result = apm::run_render_job(scene, settings, nullptr, hooks, d.cl.get());
        } catch (const apm::Interrupted&) {
            if (!error) throw;
        }
    }
    if (error) {
        error->restore();
        throw py::error_already_set();
    }
    return {std::move(result), scene.output.exposure, {}};
}

void write_outputs(const PyRender& r, const std::vector<std::string>& images,
                   const std::string& layers, bool stats, bool dump_photons) {
    const apm::OutputWriter writer({images, layers, stats, dump_photons});
    py::gil_scoped_release release;
    writer.prepare();
    writer.write(*r.result, r.exposure);
}

PyRender render_pass(const PyScene& s, const Overrides& extra, const std::string& key,
                     int index, float r1_caustic, float r1_global, int threads,
                     const std::string& device_spec) {
    apm::Scene scene = scene_errors([&] { return load_from(s, extra); });
    auto result = std::make_shared<apm::RenderResult>();
    std::string render_stats;
    {
        py::gil_scoped_release release;
        Device& d = device(device_spec, threads);
        std::lock_guard lock(d.lock);
        PassCache& cache = pass_cache();
        std::lock_guard cache_lock(cache.lock);
        if (!cache.renderer || cache.key != key) {
            cache.renderer.reset();  // its device buffers go before the next one's
            cache.renderer = std::make_unique<apm::PassRenderer>(scene, threads, *d.cl);
            cache.key = key;
        }
        *result = cache.renderer->render(index, r1_caustic, r1_global);
        render_stats = cache.renderer->render_stats().dump();
    }
    return {std::move(result), scene.output.exposure, std::move(render_stats)};
}

// PassMean for Python: passes added in index order, the mean as a Render.
struct PyPassMean {
    float alpha;
    std::unique_ptr<apm::PassMean> mean;
    float exposure = 0;
    nlohmann::json patch = nlohmann::json::object();

    void add(const PyRender& pass, int index, double seconds) {
        if (!mean) {
            mean = std::make_unique<apm::PassMean>(
                alpha, nlohmann::json::parse(pass.render_stats), pass.result->camera);
            mean->merge_stats(patch);
            exposure = pass.exposure;
        }
        apm::RenderResult copy = *pass.result;
        mean->add(std::move(copy), index, seconds);
    }
    void need() const {
        if (!mean || mean->passes() == 0)
            throw std::runtime_error("PassMean: no pass added");
    }
};

}  // namespace

PYBIND11_MODULE(_engine, m) {
    m.doc() = "apm-engine in-process (docs/PYTHON.md); use the apm package, not this.";
    apm::log::init_logging("warning");  // the engine's warnings on stderr
    py::register_exception<apm::OutputError>(m, "OutputError", PyExc_OSError);
    py::register_exception<apm::ClError>(m, "ClError", PyExc_RuntimeError);
    py::register_exception<apm::Interrupted>(m, "Interrupted", PyExc_RuntimeError);

    py::class_<PyScene>(m, "Scene")
        .def_property_readonly("path", [](const PyScene& s) { return s.path; })
        .def_property_readonly("width", [](const PyScene& s) { return s.scene.width; })
        .def_property_readonly("height", [](const PyScene& s) { return s.scene.height; })
        .def_property_readonly("overrides", [](const PyScene& s) { return s.overrides; })
        .def("settings_json", [](const PyScene& s) { return s.scene.settings.dump(); });
    m.def(
        "load_scene",
        [](const std::string& path, std::optional<std::string> text,
           const Overrides& overrides) {
            PyScene s{path, std::move(text), overrides, {}};
            s.scene = scene_errors([&] { return load_from(s, {}); });
            return s;
        },
        py::arg("path"), py::arg("text"), py::arg("overrides"));

    m.def(
        "scene_files",
        [](const std::string& path, std::optional<std::string> text,
           const Overrides& overrides) {
            apm::InputFileLog log;
            PyScene s{path, std::move(text), overrides, {}};
            scene_errors([&] { return load_from(s, {}); });
            return log.files;
        },
        py::arg("path"), py::arg("text"), py::arg("overrides"));
    py::class_<LayerView>(m, "LayerView", py::buffer_protocol())
        .def_buffer([](const LayerView& v) {
            std::vector<py::ssize_t> strides(v.shape.size());
            py::ssize_t stride = sizeof(float);
            for (size_t i = v.shape.size(); i-- > 0;) {
                strides[i] = stride;
                stride *= v.shape[i];
            }
            return py::buffer_info(const_cast<float*>(v.data), sizeof(float),
                                   py::format_descriptor<float>::format(),
                                   py::ssize_t(v.shape.size()), v.shape, strides,
                                   /*readonly=*/true);
        });
    py::class_<PyRender>(m, "Render")
        .def("layer", &layer_view, py::arg("name"))
        .def("stats_json", [](const PyRender& r) { return r.result->stats.dump(); })
        .def_property_readonly("interrupted",
                               [](const PyRender& r) { return r.result->interrupted; })
        .def_property_readonly("caustic_radius",
                               [](const PyRender& r) { return r.result->caustic_radius; })
        .def_property_readonly("global_radius",
                               [](const PyRender& r) { return r.result->global_radius; })
        .def(py::pickle(&render_state, &render_from_state))
        .def("write", &write_outputs, py::arg("images"), py::arg("layers"),
             py::arg("stats"), py::arg("dump_photons"));
    m.def("render_pass", &render_pass, py::arg("scene"), py::arg("overrides"),
          py::arg("key"), py::arg("index"), py::arg("r1_caustic"), py::arg("r1_global"),
          py::arg("threads"), py::arg("device"));
    py::class_<PyPassMean>(m, "PassMean")
        .def(py::init([](float alpha) {
                 return PyPassMean{alpha, nullptr};
             }),
             py::arg("alpha"))
        .def("add", &PyPassMean::add, py::arg("pass_"), py::arg("index"),
             py::arg("seconds"))
        .def_property_readonly(
            "passes", [](const PyPassMean& p) { return p.mean ? p.mean->passes() : 0; })
        .def("merge_stats",
             [](PyPassMean& p, const std::string& patch) {
                 const auto j = nlohmann::json::parse(patch);
                 p.patch.merge_patch(j);
                 if (p.mean) p.mean->merge_stats(j);
             })
        .def("mean",
             [](const PyPassMean& p) {
                 p.need();
                 return PyRender{
                     std::make_shared<apm::RenderResult>(p.mean->mean()), p.exposure, {}};
             })
        .def("finish", [](PyPassMean& p, const std::string& stopped_by) {
            p.need();
            auto r = std::make_shared<apm::RenderResult>(p.mean->finish(stopped_by));
            p.mean.reset();
            return PyRender{std::move(r), p.exposure, {}};
        });
    m.def("render", &render, py::arg("scene"), py::arg("overrides"), py::arg("threads"),
          py::arg("device"), py::arg("progress"));
    m.def(
        "progressive_overrides",
        [](int passes, double time) {
            Overrides out;
            for (auto& o : apm::progressive_overrides(passes, time))
                out.emplace_back(o.path, o.value);
            return out;
        },
        py::arg("passes"), py::arg("time"));
    m.def("layer_names", [] {
        std::vector<std::string> names;
        for (const apm::FrameLayer& l : apm::kFrameLayers) names.push_back(l.name);
        return names;
    });
    m.def("version", [] { return std::string(apm::engine_version()); });
    m.def("check_device_spec",
          [](const std::string& spec) { apm::check_device_spec(spec); });
}
