#include "sail/server/egl_context.h"

#define GL_GLEXT_PROTOTYPES
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/glcorearb.h>

#include <dlfcn.h>
#include <link.h>

#include <map>
#include <mutex>
#include <set>
#include <vector>

#include "sail/common/check.h"

namespace sail::server {
namespace {

std::string EglError() {
  const EGLint e = eglGetError();
  char buf[32];
  std::snprintf(buf, sizeof buf, "0x%04x", e);
  return buf;
}

// A display on a rendering device (GPU first when there is one), else Mesa's
// surfaceless platform.
EGLDisplay OpenDisplay(std::string* platform) {
  auto query_devices =
      reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
  auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
      eglGetProcAddress("eglGetPlatformDisplayEXT"));
  if (query_devices && get_platform_display) {
    EGLint count = 0;
    EGLDeviceEXT devices[16];
    if (query_devices(16, devices, &count) && count > 0) {
      for (EGLint i = 0; i < count; ++i) {
        EGLDisplay d = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
        EGLint major = 0, minor = 0;
        if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor)) {
          *platform = "device " + std::to_string(i) + " of " + std::to_string(count);
          return d;
        }
      }
    }
  }
  if (get_platform_display) {
    EGLDisplay d =
        get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    EGLint major = 0, minor = 0;
    if (d != EGL_NO_DISPLAY && eglInitialize(d, &major, &minor)) {
      *platform = "surfaceless";
      return d;
    }
  }
  SAIL_THROW(
      "EGL: no display could be initialised (tried EGL_EXT_platform_device and Mesa surfaceless, "
      "EGL error "
      << EglError()
      << "); install libegl-mesa0 and libgl1-mesa-dri (scripts/install-deps.sh does)");
}

// The shared objects loaded in the process, by path.
std::set<std::string> LoadedObjects() {
  std::set<std::string> paths;
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* out) {
        if (info->dlpi_name && info->dlpi_name[0] != '\0')
          static_cast<std::set<std::string>*>(out)->insert(info->dlpi_name);
        return 0;
      },
      &paths);
  return paths;
}

// EGL displays are process-wide and eglInitialize does not count its
// callers, so the contexts on each display are counted here: the last one to
// go terminates the display, which ends the driver's threads (llvmpipe's
// rasterisers, its shader-cache writer) while the process still runs, not
// in exit handlers. The driver libraries that the first initialisation
// loads stay loaded (the driver keeps state in them that terminating does
// not free, and a later display reuses them instead of loading them again).
std::mutex display_mutex;
std::map<EGLDisplay, int> contexts_per_display;
bool drivers_pinned = false;

EGLDisplay AcquireDisplay(std::string* platform) {
  const std::lock_guard<std::mutex> lock(display_mutex);
  const std::set<std::string> before = drivers_pinned ? std::set<std::string>{} : LoadedObjects();
  EGLDisplay display = OpenDisplay(platform);
  if (!drivers_pinned) {
    for (const std::string& path : LoadedObjects())
      if (!before.count(path)) dlopen(path.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
    drivers_pinned = true;
  }
  ++contexts_per_display[display];
  return display;
}

void ReleaseDisplay(EGLDisplay display) {
  const std::lock_guard<std::mutex> lock(display_mutex);
  const auto it = contexts_per_display.find(display);
  if (it == contexts_per_display.end() || --it->second > 0) return;
  contexts_per_display.erase(it);
  eglTerminate(display);
  eglReleaseThread();
}

}  // namespace

EglContext::EglContext() {
  std::string platform;
  EGLDisplay display = AcquireDisplay(&platform);
  display_ = display;
  try {
    CreateContext(platform);
  } catch (...) {
    ReleaseDisplay(display);
    throw;
  }
}

void EglContext::CreateContext(const std::string& platform) {
  EGLDisplay display = display_;
  SAIL_THROW_UNLESS(eglBindAPI(EGL_OPENGL_API),
                    "EGL: OpenGL API not available (" << EglError() << ")");
  const EGLint config_attribs[] = {EGL_SURFACE_TYPE,
                                   EGL_PBUFFER_BIT,
                                   EGL_RENDERABLE_TYPE,
                                   EGL_OPENGL_BIT,
                                   EGL_RED_SIZE,
                                   8,
                                   EGL_GREEN_SIZE,
                                   8,
                                   EGL_BLUE_SIZE,
                                   8,
                                   EGL_DEPTH_SIZE,
                                   24,
                                   EGL_NONE};
  EGLConfig config = nullptr;
  EGLint configs = 0;
  if (!eglChooseConfig(display, config_attribs, &config, 1, &configs) || configs == 0) {
    // Some drivers list no pbuffer configs on a device display; the context is surfaceless anyway.
    const EGLint any_surface[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
    SAIL_THROW_UNLESS(eglChooseConfig(display, any_surface, &config, 1, &configs) && configs > 0,
                      "EGL: no OpenGL-capable config (" << EglError() << ")");
  }
  const EGLint context_attribs[] = {EGL_CONTEXT_MAJOR_VERSION,
                                    3,
                                    EGL_CONTEXT_MINOR_VERSION,
                                    3,
                                    EGL_CONTEXT_OPENGL_PROFILE_MASK,
                                    EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                                    EGL_NONE};
  EGLContext context = eglCreateContext(display, config, EGL_NO_CONTEXT, context_attribs);
  SAIL_THROW_UNLESS(context != EGL_NO_CONTEXT,
                    "EGL: cannot create an OpenGL 3.3 core context (" << EglError() << ")");
  context_ = context;
  MakeCurrent();
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  description_ =
      std::string(renderer ? renderer : "?") + " / " + (version ? version : "?") + " / " + platform;
}

EglContext::~EglContext() {
  if (context_) {
    eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
    eglDestroyContext(display_, context_);
  }
  ReleaseDisplay(display_);
}

void EglContext::MakeCurrent() {
  if (eglGetCurrentContext() == context_) return;  // already bound to this thread
  SAIL_THROW_UNLESS(eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_),
                    "EGL: cannot make the context current without a surface ("
                        << EglError() << "; needs EGL_KHR_surfaceless_context)");
}

}  // namespace sail::server
