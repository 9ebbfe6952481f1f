#include "vtkPremultipliedImageDisplay.h"

#include "vtkObjectFactory.h"
#include "vtkOpenGLQuadHelper.h"
#include "vtkOpenGLRenderUtilities.h"
#include "vtkOpenGLRenderWindow.h"
#include "vtkOpenGLShaderCache.h"
#include "vtkOpenGLState.h"
#include "vtkRenderer.h"
#include "vtkShaderProgram.h"
#include "vtkSmartPointer.h"
#include "vtkTextureObject.h"
#include "vtk_glew.h"

#include <string>

vtkStandardNewMacro(vtkPremultipliedImageDisplay);

struct vtkPremultipliedImageDisplay::Internals
{
  vtkSmartPointer<vtkTextureObject> Texture;
  std::unique_ptr<vtkOpenGLQuadHelper> Quad;
};

//------------------------------------------------------------------------------
vtkPremultipliedImageDisplay::vtkPremultipliedImageDisplay()
  : Impl(new Internals)
{
}

//------------------------------------------------------------------------------
vtkPremultipliedImageDisplay::~vtkPremultipliedImageDisplay() = default;

//------------------------------------------------------------------------------
void vtkPremultipliedImageDisplay::ReleaseGraphicsResources(vtkWindow* window)
{
  if (this->Impl->Texture)
  {
    this->Impl->Texture->ReleaseGraphicsResources(window);
  }
  // The helper holds shader and buffer objects of the window's context.
  this->Impl->Quad.reset();
}

//------------------------------------------------------------------------------
bool vtkPremultipliedImageDisplay::Draw(
  vtkRenderer* renderer, int width, int height, const float* rgba, double depth)
{
  vtkOpenGLRenderWindow* window =
    renderer ? vtkOpenGLRenderWindow::SafeDownCast(renderer->GetRenderWindow()) : nullptr;
  if (!window)
  {
    vtkErrorMacro("Draw needs a renderer of an OpenGL render window");
    return false;
  }
  Internals& impl = *this->Impl;
  if (!impl.Texture)
  {
    impl.Texture = vtkSmartPointer<vtkTextureObject>::New();
  }
  impl.Texture->SetContext(window);
  // Nearest texel: the quad covers the viewport exactly, so every pixel
  // centre is a texel centre.
  impl.Texture->SetMinificationFilter(vtkTextureObject::Nearest);
  impl.Texture->SetMagnificationFilter(vtkTextureObject::Nearest);
  impl.Texture->SetWrapS(vtkTextureObject::ClampToEdge);
  impl.Texture->SetWrapT(vtkTextureObject::ClampToEdge);
  // Half floats on the GPU (8 bytes a pixel instead of 16): 11 significant
  // bits are far beyond the framebuffer's 8, and keep faint premultiplied
  // colours (down to 6e-8) that 8-bit texels would round away.
  impl.Texture->SetInternalFormat(GL_RGBA16F);
  if (!impl.Texture->Create2DFromRaw(static_cast<unsigned int>(width),
        static_cast<unsigned int>(height), 4, VTK_FLOAT, const_cast<float*>(rgba)))
  {
    vtkErrorMacro("could not create a " << width << " x " << height << " float RGBA texture");
    return false;
  }

  if (!impl.Quad)
  {
    std::string fs = vtkOpenGLRenderUtilities::GetFullScreenQuadFragmentShaderTemplate();
    vtkShaderProgram::Substitute(
      fs, "//VTK::FSQ::Decl", "uniform sampler2D image;\nuniform float depth;\n");
    vtkShaderProgram::Substitute(fs, "//VTK::FSQ::Impl",
      "gl_FragData[0] = texture2D(image, texCoord);\ngl_FragDepth = depth;\n");
    impl.Quad.reset(new vtkOpenGLQuadHelper(window, nullptr, fs.c_str(), nullptr));
  }
  else
  {
    window->GetShaderCache()->ReadyShaderProgram(impl.Quad->Program);
  }
  if (!impl.Quad->Program)
  {
    vtkErrorMacro("could not compile the image display shader");
    return false;
  }

  vtkOpenGLState* state = window->GetState();
  vtkOpenGLState::ScopedglEnableDisable blend(state, GL_BLEND);
  vtkOpenGLState::ScopedglEnableDisable depthTest(state, GL_DEPTH_TEST);
  vtkOpenGLState::ScopedglBlendFuncSeparate blendFunction(state);
  vtkOpenGLState::ScopedglDepthMask depthMask(state);
  vtkOpenGLState::ScopedglDepthFunc depthFunction(state);
  state->vtkglEnable(GL_BLEND);
  state->vtkglBlendFunc(GL_ONE, GL_ONE_MINUS_SRC_ALPHA); // premultiplied colours
  state->vtkglEnable(GL_DEPTH_TEST);
  state->vtkglDepthFunc(GL_LEQUAL);
  state->vtkglDepthMask(GL_FALSE); // test against geometry, leave its depth alone

  impl.Texture->Activate();
  impl.Quad->Program->SetUniformi("image", impl.Texture->GetTextureUnit());
  impl.Quad->Program->SetUniformf("depth", static_cast<float>(depth));
  impl.Quad->Render();
  impl.Texture->Deactivate();
  return true;
}

//------------------------------------------------------------------------------
void vtkPremultipliedImageDisplay::PrintSelf(ostream& os, vtkIndent indent)
{
  this->Superclass::PrintSelf(os, indent);
}
