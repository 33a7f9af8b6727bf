// A headless OpenGL 3.3 core context through EGL: no display, no X server.
// Prefers EGL_EXT_platform_device (which picks a GPU where there is one),
// falls back to Mesa's surfaceless platform. Rendering goes to framebuffer
// objects; the context has no surface. The display is shared by the
// process's contexts and terminated when the last of them is destroyed, so
// no driver thread outlives the contexts.
#pragma once

#include <string>

namespace sail::server {

class EglContext {
 public:
  // Throws sail::Error saying which step failed (no EGL display, no config,
  // no GL 3.3 core context) and what to install.
  EglContext();
  ~EglContext();
  EglContext(const EglContext&) = delete;
  EglContext& operator=(const EglContext&) = delete;

  // Binds the context to the calling thread.
  void MakeCurrent();
  // "renderer / version / platform", e.g. "llvmpipe (LLVM 15) / 4.5 (Core Profile) Mesa 22.3 /
  // device".
  const std::string& description() const { return description_; }

 private:
  void CreateContext(const std::string& platform);

  void* display_ = nullptr;
  void* context_ = nullptr;
  std::string description_;
};

}  // namespace sail::server
