// Yee & Newman's perceptual metric, as the thesis used it (§4.2.2), from OpenImageIO (through the
// module io/oiio_loader.h loads).
#include "io/oiio_loader.h"
#include "metrics/image_metrics.h"

namespace lumitree {

Result<size_t> YeeFailingPixels(const ImageView& a, const ImageView& b) {
  return OiioYeeFailingPixels(a.width, a.height, a.rgb.data(), b.rgb.data());
}

}  // namespace lumitree
