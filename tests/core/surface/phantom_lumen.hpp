#pragma once
// A lumen and a cleansed CT made from a phantom's truth labels, standing in for the
// segmentation stage: lumen = colon air ∪ tagged fluid (segment 1); cleansed = the CT with the
// fluid and the air voxels that touch it (the partial-volume layer at the meniscus) set to air.
#include "core/io/label_volume.hpp"
#include "core/io/volume.hpp"
#include "core/phantom/anatomy.hpp"

namespace colonflat::testing {

struct PhantomLumen {
  Volume cleansed;
  LabelVolume lumen;
};

inline PhantomLumen lumen_from_labels(const Volume& ct, const Volume& labels) {
  PhantomLumen p{ct, LabelVolume(ct.geometry())};
  const auto& d = labels.dims();
  auto is = [&](int64_t i, int64_t j, int64_t k, phantom::Label l) {
    return labels.contains(i, j, k) && labels.at(i, j, k) == l;
  };
  for (int64_t k = 0; k < d[2]; ++k)
    for (int64_t j = 0; j < d[1]; ++j)
      for (int64_t i = 0; i < d[0]; ++i) {
        const bool fluid = is(i, j, k, phantom::kTaggedFluid);
        if (!fluid && !is(i, j, k, phantom::kColonAir)) continue;
        p.lumen.at(i, j, k) = 1;
        bool touches_fluid = fluid;
        for (int dk = -1; dk <= 1 && !touches_fluid; ++dk)
          for (int dj = -1; dj <= 1 && !touches_fluid; ++dj)
            for (int di = -1; di <= 1 && !touches_fluid; ++di)
              touches_fluid = is(i + di, j + dj, k + dk, phantom::kTaggedFluid);
        if (touches_fluid) p.cleansed.at(i, j, k) = -1000;
      }
  return p;
}

}  // namespace colonflat::testing
