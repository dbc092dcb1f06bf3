// The viewer's main loop: GLFW window, OpenGL 3 context, Dear ImGui frame, panels.
#include "viewer/app.h"

#include <GLFW/glfw3.h>
#include <fmt/format.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>
#include <spdlog/spdlog.h>

#include <algorithm>

#include "viewer/core/png_io.h"
#include "viewer/gl/texture.h"
#include "viewer/panels/panels.h"

namespace apm::viewer {

namespace {

void glfw_error_callback(int error, const char* description) {
    spdlog::error("GLFW {}: {}", error, description);
}

void keyboard(ViewerState& s) {
    const ImGuiIO& io = ImGui::GetIO();
    if (io.WantCaptureKeyboard) return;
    // ImGui 1.86's GLFW back end indexes keys by their GLFW codes.
    if (ImGui::IsKeyPressed(GLFW_KEY_F, false)) s.view.fit_pending = true;
    if (ImGui::IsKeyPressed(GLFW_KEY_1, false)) {
        s.view.fixed_zoom = 1.0f;
        s.view.fit_pending = true;
    }
    if (s.b && ImGui::IsKeyPressed(GLFW_KEY_SPACE, false)) {
        s.comp.source = s.comp.source == Source::B ? Source::A : Source::B;
        s.dirty = true;
    }
    if (s.b && ImGui::IsKeyPressed(GLFW_KEY_D, false)) {
        s.comp.source =
            s.comp.source == Source::Difference ? Source::A : Source::Difference;
        s.dirty = true;
    }
}

void sidebar(ViewerState& s, float width, float height) {
    ImGui::SetNextWindowPos(ImVec2(0, 0), ImGuiCond_Always);
    ImGui::SetNextWindowSize(ImVec2(width, height), ImGuiCond_Always);
    ImGui::Begin("apm-viewer", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                     ImGuiWindowFlags_NoCollapse);
    if (s.a)
        ImGui::Text("A: %s (%d x %d)", s.a->label.c_str(), s.a->frame.width,
                    s.a->frame.height);
    else
        ImGui::TextDisabled("no render loaded: render one below");
    if (!s.message.empty()) ImGui::TextWrapped("%s", s.message.c_str());
    if (ImGui::CollapsingHeader("View", ImGuiTreeNodeFlags_DefaultOpen)) view_panel(s);
    if (ImGui::CollapsingHeader("Overlays", ImGuiTreeNodeFlags_DefaultOpen))
        overlays_panel(s);
    if (ImGui::CollapsingHeader("Compare",
                                s.compare_open ? ImGuiTreeNodeFlags_DefaultOpen : 0))
        compare_panel(s);
    if (ImGui::CollapsingHeader("Re-render",
                                s.rerender_open ? ImGuiTreeNodeFlags_DefaultOpen : 0))
        rerender_panel(s);
    if (ImGui::CollapsingHeader("Stats", ImGuiTreeNodeFlags_DefaultOpen)) stats_panel(s);
    ImGui::End();
}

void inspector_window(ViewerState& s, float x, float width, float height) {
    ImGui::SetNextWindowPos(ImVec2(x, 0), ImGuiCond_Always);
    ImGui::SetNextWindowSize(ImVec2(width, height), ImGuiCond_Always);
    ImGui::Begin("Pixel inspector", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                     ImGuiWindowFlags_NoCollapse);
    inspector_panel(s);
    ImGui::End();
}

bool save_framebuffer(const std::string& path, int w, int h) {
    Image8 img;
    img.width = w;
    img.height = h;
    img.rgba.resize(static_cast<size_t>(w) * h * 4);
    std::vector<uint8_t> rows(img.rgba.size());
    glFinish();
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_BACK);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rows.data());
    // OpenGL's rows start at the bottom.
    const size_t stride = static_cast<size_t>(w) * 4;
    for (int y = 0; y < h; ++y)
        std::copy_n(&rows[(h - 1 - y) * stride], stride, &img.rgba[y * stride]);
    try {
        write_png(path, img);
    } catch (const std::exception& e) {
        spdlog::error("{}", e.what());
        return false;
    }
    spdlog::info("screenshot {} ({} x {})", path, w, h);
    return true;
}

}  // namespace

int run_gui(ViewerState& s, const ViewerOptions& opt) {
    const bool screenshot = !opt.screenshot.empty();
    int win_w = 0, win_h = 0;
    if (!s.show_ui && s.a) {
        const float z = opt.zoom.value_or(1.0f);
        win_w = std::max(1, static_cast<int>(s.a->frame.width * z + 0.5f));
        win_h = std::max(1, static_cast<int>(s.a->frame.height * z + 0.5f));
    } else {
        win_w = opt.window.x;
        win_h = opt.window.y;
    }

    glfwSetErrorCallback(glfw_error_callback);
    if (!glfwInit()) {
        spdlog::error("cannot open a window (no display? try xvfb-run -a)");
        return 1;
    }
    // GL 3.0 + GLSL 130, as the example.
    const char* glsl_version = "#version 130";
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 0);
    if (screenshot) glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
    std::string title = s.a ? "apm-viewer - " + s.a->label : "apm-viewer";
    GLFWwindow* window = glfwCreateWindow(win_w, win_h, title.c_str(), nullptr, nullptr);
    if (!window) {
        spdlog::error("cannot create an OpenGL 3.0 window");
        glfwTerminate();
        return 1;
    }
    glfwMakeContextCurrent(window);
    spdlog::debug("OpenGL {} ({})",
                  reinterpret_cast<const char*>(glGetString(GL_VERSION)),
                  reinterpret_cast<const char*>(glGetString(GL_RENDERER)));
    glfwSwapInterval(screenshot ? 0 : 1);

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // the layout is fixed: nothing to remember in the cwd
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForOpenGL(window, true);
    ImGui_ImplOpenGL3_Init(glsl_version);

    int code = 0;
    {
        GlTexture tex;  // released before the context goes
        if (opt.rerender && !s.start_rerender()) {
            spdlog::error("{}", s.message);
            if (screenshot) code = 1;
        }
        // A screenshot draws a few frames first (windows settle in their first frames),
        // after the re-render asked for at launch, if any.
        const int screenshot_frames = 3;
        int settled = 0;
        while (code == 0 && !glfwWindowShouldClose(window)) {
            if (screenshot) {
                glfwPollEvents();
                if (s.job.running()) glfwWaitEventsTimeout(0.05);
            } else {
                glfwWaitEventsTimeout(s.job.running() ? 0.05 : 0.25);
            }
            if (s.job.finished()) {
                if (s.collect_rerender()) {
                    spdlog::info("{}", s.message);
                } else if (screenshot) {
                    spdlog::error("{}", s.message);
                    code = 1;
                    break;
                }
            }
            if (!s.job.running()) ++settled;
            if (!screenshot && s.reload_changed()) spdlog::info("{}", s.message);

            ImGui_ImplOpenGL3_NewFrame();
            ImGui_ImplGlfw_NewFrame();
            ImGui::NewFrame();

            const float W = io.DisplaySize.x, H = io.DisplaySize.y;
            const float side = s.show_ui ? std::min(400.0f, std::floor(W * 0.34f)) : 0;
            const float insp = s.show_ui ? std::min(340.0f, std::floor(W * 0.28f)) : 0;
            if (s.show_ui) {
                sidebar(s, side, H);
                inspector_window(s, W - insp, insp, H);
                keyboard(s);
            }
            if (s.dirty) {
                if (s.a) {
                    s.image =
                        composite(*s.a, s.b ? &*s.b : nullptr, s.comp, &s.composite_note);
                    tex.upload(s.image);
                }
                s.dirty = false;
            }
            if (s.a) image_view(s, tex, ImVec2(side, 0), ImVec2(W - insp, H));

            ImGui::Render();
            int fb_w, fb_h;
            glfwGetFramebufferSize(window, &fb_w, &fb_h);
            glViewport(0, 0, fb_w, fb_h);
            glClearColor(0.12f, 0.12f, 0.13f, 1.0f);
            glClear(GL_COLOR_BUFFER_BIT);
            ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
            if (screenshot && settled >= screenshot_frames) {
                code = save_framebuffer(opt.screenshot, fb_w, fb_h) ? 0 : 1;
                break;
            }
            glfwSwapBuffers(window);
        }
    }

    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
    glfwDestroyWindow(window);
    glfwTerminate();
    return code;
}

}  // namespace apm::viewer
