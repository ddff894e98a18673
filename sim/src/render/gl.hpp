// OpenGL declarations for the renderer. OSMesa's library exports every GL entry
// point, so the prototypes are linked directly (no loader). An EGL backend on a GPU
// would need a loader here instead.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/gl.h>
#include <GL/glext.h>
