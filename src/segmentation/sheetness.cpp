// Sheetness from the Hessian (Descoteaux et al., MICCAI 2005; as used for bone by Krčah,
// Székely and Blanc, ISBI 2011): at a voxel inside a thin plate the Hessian of the smoothed CT
// has one large eigenvalue across the plate and two small ones along it. Its sign tells a
// bright plate (cortex, λ3 < 0) from a dark one (a joint space between two cortices, λ3 > 0),
// which is what lets the cut find a joint space that the threshold has filled in.
//
// The Hessian is ITK's recursive Gaussian (Deriche) derivative filter, normalised across
// scales; the measure at each scale is
//   exp(-Rsheet² / 2α²) · (1 - exp(-Rblob² / 2β²)) · (1 - exp(-Rnoise² / 2c²)),
//   Rsheet = |λ2| / |λ3|,  Rblob = |2|λ3| - |λ2| - |λ1|| / |λ3|,  Rnoise = Σ|λ| / mean(Σ|λ|),
// with α = β = c = 0.5 (the published values), |λ1| <= |λ2| <= |λ3|; the largest over the
// scales is kept.
#include <itkHessianRecursiveGaussianImageFilter.h>
#include <itkImage.h>
#include <itkImageRegionConstIterator.h>

#include <algorithm>
#include <cmath>

#include "segmentation/segmentation_detail.hpp"

namespace coxa::seg {

namespace {

using Image = itk::Image<float, 3>;

Image::Pointer to_itk(const std::vector<float>& values, const Index3& n, double spacing_mm) {
  auto image = Image::New();
  Image::RegionType region;
  Image::SizeType size;
  for (int a = 0; a < 3; ++a) size[static_cast<unsigned>(a)] = static_cast<itk::SizeValueType>(n[a]);
  region.SetSize(size);
  image->SetRegions(region);
  const double spacing[3] = {spacing_mm, spacing_mm, spacing_mm};
  image->SetSpacing(spacing);
  image->Allocate();
  std::copy(values.begin(), values.end(), image->GetBufferPointer());
  return image;
}

}  // namespace

std::vector<float> dark_sheetness(const std::vector<float>& hu, const Index3& n, double spacing_mm,
                                  const std::vector<double>& sigmas_mm, int threads) {
  constexpr double alpha = 0.5, beta = 0.5, c = 0.5;
  // Clamped to the range of bone and soft tissue: metal (a screw, a nail, thousands of HU)
  // would dominate the Hessian's mean strength, the noise term's yardstick, and weaken the
  // sheetness everywhere else.
  std::vector<float> clamped(hu.size());
  for (std::size_t v = 0; v < hu.size(); ++v) clamped[v] = std::clamp(hu[v], -200.0f, 1600.0f);
  const Image::Pointer image = to_itk(clamped, n, spacing_mm);
  std::vector<float> best(hu.size(), 0.0f);
  std::vector<float> sheet(hu.size()), strength(hu.size());
  for (double sigma : sigmas_mm) {
    using Hessian = itk::HessianRecursiveGaussianImageFilter<Image>;
    auto filter = Hessian::New();
    filter->SetInput(image);
    filter->SetSigma(sigma);
    filter->SetNormalizeAcrossScale(true);
    filter->SetNumberOfWorkUnits(static_cast<itk::ThreadIdType>(std::max(1, threads)));
    filter->Update();
    itk::ImageRegionConstIterator<Hessian::OutputImageType> it(
        filter->GetOutput(), filter->GetOutput()->GetLargestPossibleRegion());
    double strength_sum = 0;
    std::size_t v = 0;
    for (it.GoToBegin(); !it.IsAtEnd(); ++it, ++v) {
      itk::FixedArray<double, 3> eig;
      it.Get().ComputeEigenValues(eig);
      double l[3] = {eig[0], eig[1], eig[2]};
      std::sort(l, l + 3, [](double a, double b) { return std::abs(a) < std::abs(b); });
      const double a1 = std::abs(l[0]), a2 = std::abs(l[1]), a3 = std::abs(l[2]);
      strength[v] = static_cast<float>(a1 + a2 + a3);
      strength_sum += strength[v];
      if (!(a3 > 0) || l[2] < 0) {  // flat, or a bright plate: no joint space here
        sheet[v] = 0.0f;
        continue;
      }
      const double r_sheet = a2 / a3, r_blob = std::abs(2 * a3 - a2 - a1) / a3;
      sheet[v] = static_cast<float>(std::exp(-r_sheet * r_sheet / (2 * alpha * alpha)) *
                                    (1 - std::exp(-r_blob * r_blob / (2 * beta * beta))));
    }
    const double mean_strength = strength_sum / static_cast<double>(std::max<std::size_t>(1, v));
    if (!(mean_strength > 0)) continue;
    for (std::size_t u = 0; u < hu.size(); ++u) {
      const double r_noise = strength[u] / mean_strength;
      const auto s = static_cast<float>(sheet[u] * (1 - std::exp(-r_noise * r_noise / (2 * c * c))));
      best[u] = std::max(best[u], s);
    }
  }
  return best;
}

}  // namespace coxa::seg
