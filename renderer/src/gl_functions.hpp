#pragma once
// The OpenGL 3.3 core functions the renderer uses, looked up through the platform.
//
// The renderer links no libGL: every function comes from the context's own get_proc_address
// (eglGetProcAddress, OSMesaGetProcAddress or the host's loader). That keeps EGL and OSMesa
// usable side by side in one process, and the table is per renderer, so two renderers on two
// backends never share pointers.

#include <GL/glcorearb.h>

#include <string>

namespace gridlight {
class GlPlatform;
}

namespace gridlight::detail {

#define GRIDLIGHT_GL_FUNCTIONS(X)                                   \
  X(PFNGLGETERRORPROC, GetError)                                    \
  X(PFNGLGETSTRINGPROC, GetString)                                  \
  X(PFNGLGETINTEGERVPROC, GetIntegerv)                              \
  X(PFNGLENABLEPROC, Enable)                                        \
  X(PFNGLDISABLEPROC, Disable)                                      \
  X(PFNGLVIEWPORTPROC, Viewport)                                    \
  X(PFNGLSCISSORPROC, Scissor)                                      \
  X(PFNGLCLEARCOLORPROC, ClearColor)                                \
  X(PFNGLCLEARDEPTHPROC, ClearDepth)                                \
  X(PFNGLCLEARPROC, Clear)                                          \
  X(PFNGLDEPTHFUNCPROC, DepthFunc)                                  \
  X(PFNGLDEPTHMASKPROC, DepthMask)                                  \
  X(PFNGLCOLORMASKPROC, ColorMask)                                  \
  X(PFNGLBLENDFUNCPROC, BlendFunc)                                  \
  X(PFNGLPOLYGONMODEPROC, PolygonMode)                              \
  X(PFNGLPOLYGONOFFSETPROC, PolygonOffset)                          \
  X(PFNGLCULLFACEPROC, CullFace)                                    \
  X(PFNGLFRONTFACEPROC, FrontFace)                                  \
  X(PFNGLPIXELSTOREIPROC, PixelStorei)                              \
  X(PFNGLREADPIXELSPROC, ReadPixels)                                \
  X(PFNGLREADBUFFERPROC, ReadBuffer)                                \
  X(PFNGLDRAWBUFFERPROC, DrawBuffer)                                \
  X(PFNGLFINISHPROC, Finish)                                        \
  X(PFNGLGENTEXTURESPROC, GenTextures)                              \
  X(PFNGLDELETETEXTURESPROC, DeleteTextures)                        \
  X(PFNGLBINDTEXTUREPROC, BindTexture)                              \
  X(PFNGLTEXIMAGE2DPROC, TexImage2D)                                \
  X(PFNGLTEXSUBIMAGE2DPROC, TexSubImage2D)                          \
  X(PFNGLTEXIMAGE2DMULTISAMPLEPROC, TexImage2DMultisample)          \
  X(PFNGLTEXPARAMETERIPROC, TexParameteri)                          \
  X(PFNGLACTIVETEXTUREPROC, ActiveTexture)                          \
  X(PFNGLGENERATEMIPMAPPROC, GenerateMipmap)                        \
  X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers)                      \
  X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers)                \
  X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer)                      \
  X(PFNGLFRAMEBUFFERTEXTURE2DPROC, FramebufferTexture2D)            \
  X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer)      \
  X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus)        \
  X(PFNGLBLITFRAMEBUFFERPROC, BlitFramebuffer)                      \
  X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers)                    \
  X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers)              \
  X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer)                    \
  X(PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC, RenderbufferStorageMultisample) \
  X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays)                      \
  X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays)                \
  X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray)                      \
  X(PFNGLGENBUFFERSPROC, GenBuffers)                                \
  X(PFNGLDELETEBUFFERSPROC, DeleteBuffers)                          \
  X(PFNGLBINDBUFFERPROC, BindBuffer)                                \
  X(PFNGLBUFFERDATAPROC, BufferData)                                \
  X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer)              \
  X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray)      \
  X(PFNGLVERTEXATTRIB3FPROC, VertexAttrib3f)                        \
  X(PFNGLVERTEXATTRIB2FPROC, VertexAttrib2f)                        \
  X(PFNGLDRAWELEMENTSPROC, DrawElements)                            \
  X(PFNGLDRAWARRAYSPROC, DrawArrays)                                \
  X(PFNGLCREATESHADERPROC, CreateShader)                            \
  X(PFNGLSHADERSOURCEPROC, ShaderSource)                            \
  X(PFNGLCOMPILESHADERPROC, CompileShader)                          \
  X(PFNGLGETSHADERIVPROC, GetShaderiv)                              \
  X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog)                    \
  X(PFNGLDELETESHADERPROC, DeleteShader)                            \
  X(PFNGLCREATEPROGRAMPROC, CreateProgram)                          \
  X(PFNGLATTACHSHADERPROC, AttachShader)                            \
  X(PFNGLLINKPROGRAMPROC, LinkProgram)                              \
  X(PFNGLGETPROGRAMIVPROC, GetProgramiv)                            \
  X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog)                  \
  X(PFNGLDELETEPROGRAMPROC, DeleteProgram)                          \
  X(PFNGLUSEPROGRAMPROC, UseProgram)                                \
  X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation)                \
  X(PFNGLUNIFORM1IPROC, Uniform1i)                                  \
  X(PFNGLUNIFORM1FPROC, Uniform1f)                                  \
  X(PFNGLUNIFORM2FPROC, Uniform2f)                                  \
  X(PFNGLUNIFORM3FPROC, Uniform3f)                                  \
  X(PFNGLUNIFORM4FPROC, Uniform4f)                                  \
  X(PFNGLUNIFORMMATRIX3FVPROC, UniformMatrix3fv)                    \
  X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv)

struct GlFunctions {
#define GRIDLIGHT_GL_DECLARE(type, name) type name = nullptr;
  GRIDLIGHT_GL_FUNCTIONS(GRIDLIGHT_GL_DECLARE)
#undef GRIDLIGHT_GL_DECLARE

  // Looks every function up; the context must be current. Throws InvalidState naming the first
  // function the platform does not provide.
  void load(GlPlatform& platform);
};

// Name of a GL error code ("GL_OUT_OF_MEMORY").
const char* gl_error_name(GLenum error);

// Throws InvalidState("OpenGL error GL_... while <what>") when the context has an error pending.
// Out-of-memory comes out here for framebuffers too large for the driver.
void check_gl(const GlFunctions& gl, const char* what);

}  // namespace gridlight::detail
