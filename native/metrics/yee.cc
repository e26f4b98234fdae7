// Yee & Newman's perceptual metric, as the thesis used it (§4.2.2), from OpenImageIO.
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include "metrics/image_metrics.h"

namespace lumitree {

Result<size_t> YeeFailingPixels(const ImageView& a, const ImageView& b) {
  OIIO::ImageSpec spec(a.width, a.height, 3, OIIO::TypeDesc::FLOAT);
  OIIO::ImageBuf ia(spec, const_cast<float*>(a.rgb.data()));
  OIIO::ImageBuf ib(spec, const_cast<float*>(b.rgb.data()));
  OIIO::ImageBufAlgo::CompareResults result{};
  const int fails = OIIO::ImageBufAlgo::compare_Yee(ia, ib, result);
  if (fails < 0) return Status::Error("Yee comparison failed: " + OIIO::geterror());
  return static_cast<size_t>(fails);
}

}  // namespace lumitree
