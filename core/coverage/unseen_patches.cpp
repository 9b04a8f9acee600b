#include "core/coverage/unseen_patches.hpp"

#include <algorithm>
#include <limits>
#include <numeric>

#include "core/common/errors.hpp"
#include "core/coverage/flythrough_visibility.hpp"

namespace colonflat::coverage {

namespace {

// Union-find with path halving: the regions' roots.
struct Regions {
  explicit Regions(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), size_t(0)); }
  size_t root(size_t i) {
    while (parent[i] != i) i = parent[i] = parent[parent[i]];
    return i;
  }
  void join(size_t a, size_t b) { parent[root(a)] = root(b); }
  std::vector<size_t> parent;
};

}  // namespace

std::vector<UnseenPatch> unseen_patches(const std::vector<Eigen::Vector3f>& positions,
                                        const std::vector<std::array<int32_t, 3>>& triangles,
                                        const std::vector<float>& arclength_mm,
                                        const std::vector<uint8_t>& seen, uint8_t flights,
                                        double min_area_mm2) {
  if (positions.size() != arclength_mm.size() || positions.size() != seen.size())
    throw InvalidInputError("unseen patches: " + std::to_string(positions.size()) + " positions, " +
                            std::to_string(arclength_mm.size()) + " arclengths and " +
                            std::to_string(seen.size()) + " visibilities must agree");
  if ((flights & (kSeenAntegrade | kSeenRetrograde)) == 0)
    throw InvalidInputError("unseen patches: name the antegrade or the retrograde flight, or both");
  const std::vector<double> area = vertex_areas(positions, triangles);  // checks the indices
  auto unseen = [&](int32_t i) { return (seen[size_t(i)] & flights) == 0; };
  Regions regions(positions.size());
  for (const auto& t : triangles)
    for (int e = 0; e < 3; ++e)
      if (unseen(t[e]) && unseen(t[(e + 1) % 3]))
        regions.join(size_t(t[e]), size_t(t[(e + 1) % 3]));

  std::vector<UnseenPatch> patches;
  std::vector<int32_t> patch_of_root(positions.size(), -1);
  for (size_t i = 0; i < positions.size(); ++i) {
    if (!unseen(int32_t(i))) continue;
    int32_t& k = patch_of_root[regions.root(i)];
    if (k < 0) {
      k = int32_t(patches.size());
      UnseenPatch& fresh = patches.emplace_back();
      fresh.center_lps.setZero();
      fresh.from_mm = std::numeric_limits<double>::infinity();
      fresh.to_mm = -fresh.from_mm;
    }
    UnseenPatch& p = patches[size_t(k)];
    ++p.vertices;
    p.area_mm2 += area[i];
    p.arclength_mm += area[i] * arclength_mm[i];
    p.center_lps += area[i] * positions[i].cast<double>();
    p.from_mm = std::min(p.from_mm, double(arclength_mm[i]));
    p.to_mm = std::max(p.to_mm, double(arclength_mm[i]));
  }
  std::vector<UnseenPatch> out;
  for (UnseenPatch& p : patches) {
    if (p.area_mm2 < min_area_mm2 || p.area_mm2 <= 0) continue;
    p.arclength_mm /= p.area_mm2;
    p.center_lps /= p.area_mm2;
    out.push_back(p);
  }
  std::sort(out.begin(), out.end(),
            [](const UnseenPatch& a, const UnseenPatch& b) { return a.area_mm2 > b.area_mm2; });
  return out;
}

}  // namespace colonflat::coverage
