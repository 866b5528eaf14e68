#include "renderer.hpp"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "camera.hpp"
#include "context.hpp"
#include "fonts.hpp"
#include "gl.hpp"
#include "hud.hpp"
#include "plot.hpp"
#include "scene_overlays.hpp"
#include "shaders.hpp"

namespace render {
Rgb default_body_color(const std::string& name) {
  std::string n = name;
  for (auto& c : n) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  // Tissue colours kept away from the point sets' red and blue: a muted rose-grey kidney, cream
  // tumours, a sage grey for anything else.
  if (n.find("kidney") != std::string::npos) return {0.74f, 0.62f, 0.64f};
  if (n.find("tumo") != std::string::npos) return {0.95f, 0.88f, 0.70f};
  return {0.66f, 0.74f, 0.66f};
}

Rgb body_color(const Panel& p, const RenderOptions& o, size_t i, const std::string& name) {
  if (i < p.colors.size()) return p.colors[i];
  if (i < o.bodies.size() && o.bodies[i].has_color) {
    const sim::Vec3& c = o.bodies[i].color;
    return {float(c.x()), float(c.y()), float(c.z())};
  }
  return default_body_color(name);
}

struct Renderer::Impl {
  GlContext& ctx;
  GLuint mesh_prog = 0, point_prog = 0, line_prog = 0, imgui_prog = 0;
  GLuint vao = 0, vbo = 0, ebo = 0;
  GLuint sphere_vbo = 0, sphere_ebo = 0, sphere_vao = 0;
  GLsizei sphere_count = 0;
  GLuint fbo_ms = 0, rb_color_ms = 0, rb_depth_ms = 0, fbo_res = 0, rb_color_res = 0;
  int fb_w = 0, fb_h = 0, fb_samples = -1;
  GLuint font_tex = 0;
  ImGuiContext* imgui = nullptr;
  std::vector<float> scratch;
  std::vector<uint32_t> idx;

  explicit Impl(GlContext& c) : ctx(c) {
    ctx.make_current();
    mesh_prog = program("mesh.vert", "mesh.frag");
    point_prog = program("points.vert", "points.frag");
    line_prog = program("lines.vert", "lines.frag");
    imgui_prog = program("imgui.vert", "imgui.frag");
    gl::GenVertexArrays(1, &vao);
    gl::GenBuffers(1, &vbo);
    gl::GenBuffers(1, &ebo);
    build_sphere();
    IMGUI_CHECKVERSION();
    imgui = ImGui::CreateContext();
    ImGui::SetCurrentContext(imgui);
    ImGuiIO& io = ImGui::GetIO();
    io.IniFilename = nullptr;  // deterministic layout: no ini file
    io.BackendFlags |= ImGuiBackendFlags_RendererHasVtxOffset;
    io.LogFilename = nullptr;
    unsigned char* px = nullptr;
    int w = 0, h = 0;
    load_fonts(*io.Fonts);
    io.Fonts->GetTexDataAsRGBA32(&px, &w, &h);
    gl::GenTextures(1, &font_tex);
    gl::BindTexture(GL_TEXTURE_2D, font_tex);
    gl::TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    gl::TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    gl::PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl::TexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, w, h, 0, GL_RGBA, GL_UNSIGNED_BYTE, px);
    io.Fonts->SetTexID(reinterpret_cast<ImTextureID>(static_cast<intptr_t>(font_tex)));
    ImGui::StyleColorsDark();
    ImGuiStyle& st = ImGui::GetStyle();
    st.WindowRounding = 4;
    st.Colors[ImGuiCol_WindowBg].w = 0.78f;
    gl::check("renderer set-up");
  }
  ~Impl() {
    ctx.make_current();
    ImGui::DestroyContext(imgui);
    gl::DeleteTextures(1, &font_tex);
    free_fbo();
    GLuint bufs[] = {vbo, ebo, sphere_vbo, sphere_ebo};
    gl::DeleteBuffers(4, bufs);
    GLuint vaos[] = {vao, sphere_vao};
    gl::DeleteVertexArrays(2, vaos);
    for (GLuint p : {mesh_prog, point_prog, line_prog, imgui_prog}) gl::DeleteProgram(p);
  }

  void build_sphere() {
    const int nu = 48, nv = 24;
    std::vector<float> v;
    std::vector<uint32_t> id;
    for (int j = 0; j <= nv; ++j)
      for (int i = 0; i <= nu; ++i) {
        double th = M_PI * j / nv, ph = 2 * M_PI * i / nu;
        float x = float(std::sin(th) * std::cos(ph)), y = float(std::sin(th) * std::sin(ph)), z = float(std::cos(th));
        v.insert(v.end(), {x, y, z, x, y, z});
      }
    for (int j = 0; j < nv; ++j)
      for (int i = 0; i < nu; ++i) {
        uint32_t a = j * (nu + 1) + i, b = a + 1, c = a + (nu + 1), d = c + 1;
        id.insert(id.end(), {a, c, b, b, c, d});
      }
    gl::GenVertexArrays(1, &sphere_vao);
    gl::GenBuffers(1, &sphere_vbo);
    gl::GenBuffers(1, &sphere_ebo);
    gl::BindVertexArray(sphere_vao);
    gl::BindBuffer(GL_ARRAY_BUFFER, sphere_vbo);
    gl::BufferData(GL_ARRAY_BUFFER, v.size() * sizeof(float), v.data(), GL_STATIC_DRAW);
    gl::BindBuffer(GL_ELEMENT_ARRAY_BUFFER, sphere_ebo);
    gl::BufferData(GL_ELEMENT_ARRAY_BUFFER, id.size() * sizeof(uint32_t), id.data(), GL_STATIC_DRAW);
    float_attribs(3, 3);
    sphere_count = static_cast<GLsizei>(id.size());
    gl::BindVertexArray(0);
  }

  void free_fbo() {
    if (fbo_ms) gl::DeleteFramebuffers(1, &fbo_ms);
    if (fbo_res) gl::DeleteFramebuffers(1, &fbo_res);
    GLuint rbs[] = {rb_color_ms, rb_depth_ms, rb_color_res};
    for (GLuint r : rbs)
      if (r) gl::DeleteRenderbuffers(1, &r);
    fbo_ms = fbo_res = rb_color_ms = rb_depth_ms = rb_color_res = 0;
  }
  void ensure_fbo(int w, int h, int samples) {
    if (w == fb_w && h == fb_h && samples == fb_samples) return;
    free_fbo();
    fb_w = w;
    fb_h = h;
    fb_samples = samples;
    gl::GenFramebuffers(1, &fbo_ms);
    gl::BindFramebuffer(GL_FRAMEBUFFER, fbo_ms);
    gl::GenRenderbuffers(1, &rb_color_ms);
    gl::BindRenderbuffer(GL_RENDERBUFFER, rb_color_ms);
    gl::RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_RGBA8, w, h);
    gl::FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_color_ms);
    gl::GenRenderbuffers(1, &rb_depth_ms);
    gl::BindRenderbuffer(GL_RENDERBUFFER, rb_depth_ms);
    gl::RenderbufferStorageMultisample(GL_RENDERBUFFER, samples, GL_DEPTH_COMPONENT24, w, h);
    gl::FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, rb_depth_ms);
    if (gl::CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("render: multisampled framebuffer incomplete");
    gl::GenFramebuffers(1, &fbo_res);
    gl::BindFramebuffer(GL_FRAMEBUFFER, fbo_res);
    gl::GenRenderbuffers(1, &rb_color_res);
    gl::BindRenderbuffer(GL_RENDERBUFFER, rb_color_res);
    gl::RenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, w, h);
    gl::FramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, rb_color_res);
    if (gl::CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
      throw std::runtime_error("render: resolve framebuffer incomplete");
    gl::check("framebuffer set-up");
  }

  // Indexed triangles of the bound array: opaque as they come; translucent blended without depth
  // writes, back faces first, so a body's far side shows through its near side.
  void draw_maybe_translucent(bool translucent, GLsizei count) {
    if (!translucent) {
      gl::DrawElements(GL_TRIANGLES, count, GL_UNSIGNED_INT, nullptr);
      return;
    }
    gl::Enable(GL_BLEND);
    gl::BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    gl::DepthMask(GL_FALSE);
    gl::Enable(GL_CULL_FACE);
    gl::CullFace(GL_FRONT);
    gl::DrawElements(GL_TRIANGLES, count, GL_UNSIGNED_INT, nullptr);
    gl::CullFace(GL_BACK);
    gl::DrawElements(GL_TRIANGLES, count, GL_UNSIGNED_INT, nullptr);
    gl::Disable(GL_CULL_FACE);
    gl::DepthMask(GL_TRUE);
    gl::Disable(GL_BLEND);
  }

  void draw_scene(const Panel& pn, const RenderOptions& o, int vx, int vy, int vw, int vh) {
    const sim::FrameSnapshot& f = *pn.frame;
    gl::Viewport(vx, vy, vw, vh);
    const sim::Vec3 eye = pn.camera.position;
    const Mat4 view = view_matrix(pn.camera);
    const Mat4 vp = projection_matrix(pn.camera, f, vw, vh) * view;
    const V3f key = (view.block<3, 3>(0, 0).transpose() * V3f(0.5f, 0.8f, 1.0f)).normalized();  // camera-attached light
    const V3f fill = (view.block<3, 3>(0, 0).transpose() * V3f(-0.8f, -0.3f, 0.4f)).normalized();
    gl::Enable(GL_DEPTH_TEST);
    gl::DepthFunc(GL_LESS);
    gl::UseProgram(mesh_prog);
    set_mat(mesh_prog, "u_model", Mat4::Identity());
    set_mat(mesh_prog, "u_mvp", vp);
    gl::Uniform3f(gl::GetUniformLocation(mesh_prog, "u_eye"), float(eye.x()), float(eye.y()), float(eye.z()));
    gl::Uniform3f(gl::GetUniformLocation(mesh_prog, "u_key_dir"), key.x(), key.y(), key.z());
    gl::Uniform3f(gl::GetUniformLocation(mesh_prog, "u_fill_dir"), fill.x(), fill.y(), fill.z());
    gl::Uniform1f(gl::GetUniformLocation(mesh_prog, "u_shininess"), 48.0f);
    gl::Uniform1f(gl::GetUniformLocation(mesh_prog, "u_specular"), 0.25f);
    gl::BindVertexArray(vao);
    // Opaque bodies, then translucent ones and the probe over them (blended, no depth writes; back
    // faces before front faces), so what lies behind a translucent surface shows.
    auto opacity = [&](size_t bi) { return bi < o.bodies.size() ? o.bodies[bi].opacity : 1.0; };
    for (int pass = 0; pass < 2; ++pass)
      for (size_t bi = 0; bi < f.bodies.size(); ++bi) {
        const bool translucent = opacity(bi) < 1.0;
        if (translucent != (pass == 1)) continue;
        const auto& b = f.bodies[bi];
        const sim::MatX3 N = sim::vertex_normals(b.x, *b.faces);
        scratch.resize(static_cast<size_t>(b.x.rows()) * 6);
        for (int i = 0; i < b.x.rows(); ++i)
          for (int k = 0; k < 3; ++k) {
            scratch[i * 6 + k] = float(b.x(i, k));
            scratch[i * 6 + 3 + k] = float(N(i, k));
          }
        idx.resize(static_cast<size_t>(b.faces->rows()) * 3);
        for (int t = 0; t < b.faces->rows(); ++t)
          for (int k = 0; k < 3; ++k) idx[t * 3 + k] = static_cast<uint32_t>((*b.faces)(t, k));
        gl::BindBuffer(GL_ARRAY_BUFFER, vbo);
        gl::BufferData(GL_ARRAY_BUFFER, scratch.size() * sizeof(float), scratch.data(), GL_STREAM_DRAW);
        gl::BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
        gl::BufferData(GL_ELEMENT_ARRAY_BUFFER, idx.size() * sizeof(uint32_t), idx.data(), GL_STREAM_DRAW);
        float_attribs(3, 3);
        set_rgb(mesh_prog, "u_color", body_color(pn, o, bi, b.name));
        gl::Uniform1f(gl::GetUniformLocation(mesh_prog, "u_alpha"), float(opacity(bi)));
        gl::Enable(GL_POLYGON_OFFSET_FILL);
        gl::PolygonOffset(1.0f, 1.0f);
        draw_maybe_translucent(translucent, static_cast<GLsizei>(idx.size()));
        gl::Disable(GL_POLYGON_OFFSET_FILL);
      }
    if (f.has_probe) {
      gl::BindVertexArray(sphere_vao);
      Mat4 model = Mat4::Identity();
      model.block<3, 3>(0, 0) *= float(f.probe_radius);
      model.block<3, 1>(0, 3) = f.probe_center.cast<float>();
      set_mat(mesh_prog, "u_model", model);
      set_mat(mesh_prog, "u_mvp", vp * model);
      set_rgb(mesh_prog, "u_color", o.probe_color);
      gl::Uniform1f(gl::GetUniformLocation(mesh_prog, "u_specular"), 0.45f);
      gl::Uniform1f(gl::GetUniformLocation(mesh_prog, "u_alpha"), float(o.probe_opacity));
      draw_maybe_translucent(o.probe_opacity < 1.0, sphere_count);
    }
    gl::check("surface pass");
    draw_lines(line_prog, vao, vbo, f, o, vp);
    draw_points(point_prog, vao, vbo, f, o, vp, scratch);
  }

  void draw_imgui(int w, int h) {
    ImDrawData* dd = ImGui::GetDrawData();
    if (!dd || dd->CmdListsCount == 0) return;
    gl::Viewport(0, 0, w, h);
    gl::Enable(GL_BLEND);
    gl::BlendEquation(GL_FUNC_ADD);
    gl::BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    gl::Disable(GL_DEPTH_TEST);
    gl::Enable(GL_SCISSOR_TEST);
    gl::UseProgram(imgui_prog);
    Mat4 ortho = Mat4::Zero();
    ortho(0, 0) = 2.0f / float(w);
    ortho(1, 1) = -2.0f / float(h);
    ortho(2, 2) = -1.0f;
    ortho(0, 3) = -1.0f;
    ortho(1, 3) = 1.0f;
    ortho(3, 3) = 1.0f;
    set_mat(imgui_prog, "u_proj", ortho);
    gl::Uniform1i(gl::GetUniformLocation(imgui_prog, "u_tex"), 0);
    gl::ActiveTexture(GL_TEXTURE0);
    gl::BindVertexArray(vao);
    gl::BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl::BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
    gl::EnableVertexAttribArray(0);
    gl::VertexAttribPointer(0, 2, GL_FLOAT, GL_FALSE, sizeof(ImDrawVert),
                            reinterpret_cast<void*>(offsetof(ImDrawVert, pos)));
    gl::EnableVertexAttribArray(1);
    gl::VertexAttribPointer(1, 2, GL_FLOAT, GL_FALSE, sizeof(ImDrawVert),
                            reinterpret_cast<void*>(offsetof(ImDrawVert, uv)));
    gl::EnableVertexAttribArray(2);
    gl::VertexAttribPointer(2, 4, GL_UNSIGNED_BYTE, GL_TRUE, sizeof(ImDrawVert),
                            reinterpret_cast<void*>(offsetof(ImDrawVert, col)));
    for (int n = 0; n < dd->CmdListsCount; ++n) {
      const ImDrawList* cl = dd->CmdLists[n];
      gl::BufferData(GL_ARRAY_BUFFER, cl->VtxBuffer.Size * sizeof(ImDrawVert), cl->VtxBuffer.Data, GL_STREAM_DRAW);
      gl::BufferData(GL_ELEMENT_ARRAY_BUFFER, cl->IdxBuffer.Size * sizeof(ImDrawIdx), cl->IdxBuffer.Data,
                     GL_STREAM_DRAW);
      for (int c = 0; c < cl->CmdBuffer.Size; ++c) {
        const ImDrawCmd& cmd = cl->CmdBuffer[c];
        if (cmd.UserCallback) continue;
        const ImVec4 r = cmd.ClipRect;
        if (r.z <= r.x || r.w <= r.y) continue;
        gl::Scissor(int(r.x), int(float(h) - r.w), int(r.z - r.x), int(r.w - r.y));
        gl::BindTexture(GL_TEXTURE_2D, static_cast<GLuint>(reinterpret_cast<intptr_t>(cmd.GetTexID())));
        // VtxOffset: draw lists with more than 64k vertices (long plots) under 16-bit indices.
        gl::DrawElementsBaseVertex(GL_TRIANGLES, static_cast<GLsizei>(cmd.ElemCount),
                                   sizeof(ImDrawIdx) == 2 ? GL_UNSIGNED_SHORT : GL_UNSIGNED_INT,
                                   reinterpret_cast<void*>(cmd.IdxOffset * sizeof(ImDrawIdx)),
                                   static_cast<GLint>(cmd.VtxOffset));
      }
    }
    gl::DisableVertexAttribArray(2);
    gl::Disable(GL_SCISSOR_TEST);
    gl::Disable(GL_BLEND);
    gl::check("HUD pass");
  }

  void render(const std::vector<Panel>& panels, const RenderOptions& o, Image& out) {
    if (panels.empty()) throw std::runtime_error("render: no panels");
    if (o.width < 16 || o.height < 16 || o.width > 8192 || o.height > 8192)
      throw std::runtime_error("render: expected a resolution between 16 and 8192 pixels");
    ctx.make_current();
    ImGui::SetCurrentContext(imgui);
    const int samples = o.msaa_samples > 1 ? o.msaa_samples : 0;
    ensure_fbo(o.width, o.height, samples);
    gl::BindFramebuffer(GL_FRAMEBUFFER, fbo_ms);
    gl::Viewport(0, 0, o.width, o.height);
    gl::ClearColor(o.background[0], o.background[1], o.background[2], 1.0f);
    gl::Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    const int n = static_cast<int>(panels.size());
    const int cols = o.columns > 0 ? std::min(o.columns, n) : n, rows = (n + cols - 1) / cols;
    const int pw = o.width / cols, ph = o.height / rows;
    // Panel i sits at column i % cols, row i / cols from the top (GL viewports count from the bottom).
    for (int i = 0; i < n; ++i) draw_scene(panels[i], o, i % cols * pw, o.height - (i / cols + 1) * ph, pw, ph);
    // Two passes: ImGui auto-sizes a window from the previous frame's content, so the first pass
    // lays out and the second draws. Every image is then independent of the one before it.
    build_hud(panels, o, cols, pw, ph);
    build_hud(panels, o, cols, pw, ph);
    if (o.hud || std::any_of(panels.begin(), panels.end(), [](const Panel& p) { return !p.label.empty(); }))
      draw_imgui(o.width, o.height);
    read_back(o.width, o.height, out);
  }

  // Resolves the MSAA buffer and reads it into img (its storage reused: no allocation, and no
  // fresh pages to fault in, when it already has the size), rows flipped in place to top-down.
  void read_back(int width, int height, Image& img) {
    gl::BindFramebuffer(GL_READ_FRAMEBUFFER, fbo_ms);
    gl::BindFramebuffer(GL_DRAW_FRAMEBUFFER, fbo_res);
    gl::BlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    gl::BindFramebuffer(GL_READ_FRAMEBUFFER, fbo_res);
    gl::ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl::PixelStorei(GL_PACK_ALIGNMENT, 1);
    img.width = width;
    img.height = height;
    img.rgba.resize(static_cast<size_t>(width) * height * 4);
    gl::ReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, img.rgba.data());
    gl::check("resolve and read-back");
    const size_t row = static_cast<size_t>(width) * 4;
    for (int y = 0; y < height / 2; ++y) {  // GL rows are bottom-up
      uint8_t* a = img.rgba.data() + static_cast<size_t>(y) * row;
      std::swap_ranges(a, a + row, img.rgba.data() + static_cast<size_t>(height - 1 - y) * row);
    }
    for (size_t k = 3; k < img.rgba.size(); k += 4) img.rgba[k] = 255;  // opaque (blending touched alpha)
    gl::BindFramebuffer(GL_FRAMEBUFFER, 0);
  }

  Image plot(const Plot& pl, int width, int height) {
    if (width < 64 || height < 64 || width > 8192 || height > 8192)
      throw std::runtime_error("plot: expected a size between 64 and 8192 pixels");
    ctx.make_current();
    ImGui::SetCurrentContext(imgui);
    ensure_fbo(width, height, 4);
    gl::BindFramebuffer(GL_FRAMEBUFFER, fbo_ms);
    gl::Viewport(0, 0, width, height);
    gl::ClearColor(1, 1, 1, 1);
    gl::Clear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    build_plot(pl, width, height);
    draw_imgui(width, height);
    Image img;
    read_back(width, height, img);
    return img;
  }
};

Renderer::Renderer(GlContext& ctx) : impl_(std::make_unique<Impl>(ctx)) {}
Renderer::~Renderer() = default;
Image Renderer::render(const std::vector<Panel>& panels, const RenderOptions& opt) {
  Image img;
  impl_->render(panels, opt, img);
  return img;
}
void Renderer::render_into(const std::vector<Panel>& panels, const RenderOptions& opt, Image& out) {
  impl_->render(panels, opt, out);
}
Image Renderer::plot(const Plot& p, int width, int height) { return impl_->plot(p, width, height); }

}  // namespace render
