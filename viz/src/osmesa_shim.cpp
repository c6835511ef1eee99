// Why this file exists
// --------------------
// Debian's VTK 9.1 is built for X only: its GLEW resolves every GL entry point through
// glXGetProcAddressARB and, inside glewInit, asks GLX for the current display. We render with
// an OSMesa context and no X server, and glvnd's GLX knows nothing about OSMesa contexts, so
// those calls would return dispatch stubs that draw nothing ("GLEW could not be initialized:
// Missing GL version") or crash inside libX11.
//
// The definitions below interpose the few glX* symbols GLEW uses: procedure addresses come from
// OSMesa, and GLX answers for a placeholder display that no X function ever sees (GLEW 2.2
// fails with error 4, "Unknown error", when there is no current display at all). It reports
// GLX 1.4 with no extensions, so GLEW asks for nothing more. The symbols are exported from whatever
// binary links sloshsph_viz (see the link options in viz/CMakeLists.txt) so that libGLEW binds to
// them instead of libGLX's. GL 1.1 functions that VTK calls directly resolve to libOSMesa's because
// libOSMesa is linked ahead of VTK's GL libraries.
//
// GL/glx.h is deliberately not included: it would pull in Xlib types we do not need. C linkage
// carries no types, so opaque pointers are enough.
#include <GL/osmesa.h>

#include <cstring>

namespace {
using ProcAddress = void (*)();
// Stands in for the X Display*: only the shim functions below ever receive it.
char placeholder_display;
}  // namespace

extern "C" {

void* glXGetCurrentDisplay() {
  return &placeholder_display;
}

int glXQueryVersion(void* /*display*/, int* major, int* minor) {
  if (major) *major = 1;
  if (minor) *minor = 4;
  return 1;  // True
}

const char* glXGetClientString(void* /*display*/, int /*name*/) {
  return "";
}

ProcAddress glXGetProcAddressARB(const unsigned char* name) {
  const char* text = reinterpret_cast<const char*>(name);
  if (std::strncmp(text, "glX", 3) == 0) {
    // GLEW checks that GLX 1.2 entry points exist before asking for the display.
    if (std::strcmp(text, "glXGetCurrentDisplay") == 0) {
      return reinterpret_cast<ProcAddress>(&glXGetCurrentDisplay);
    }
    if (std::strcmp(text, "glXQueryVersion") == 0) {
      return reinterpret_cast<ProcAddress>(&glXQueryVersion);
    }
    if (std::strcmp(text, "glXGetClientString") == 0) {
      return reinterpret_cast<ProcAddress>(&glXGetClientString);
    }
    return nullptr;
  }
  return reinterpret_cast<ProcAddress>(OSMesaGetProcAddress(text));
}

ProcAddress glXGetProcAddress(const unsigned char* name) {
  return glXGetProcAddressARB(name);
}

}  // extern "C"
