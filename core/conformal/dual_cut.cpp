// Breadth-first search over faces from every face on B0 to the first face on B1.
#include "core/conformal/dual_cut.hpp"

#include "core/common/errors.hpp"

namespace colonflat::conformal {

namespace {

// A boundary halfedge of face f on loop `loop`, or -1.
int boundary_halfedge_on(const Halfedges& he, const std::vector<int>& loop_of, int f, int loop) {
  for (int h = 3 * f; h < 3 * f + 3; ++h)
    if (he.is_boundary(h) && loop_of[size_t(he.tail[size_t(h)])] == loop) return h;
  return -1;
}

}  // namespace

DualCut dual_cut(const Halfedges& he, const std::vector<int>& loop_of) {
  // entered_by[f]: the halfedge of f through which the search entered it (-2: not reached).
  std::vector<int> entered_by(size_t(he.num_faces()), -2);
  std::vector<int> queue;
  for (int f = 0; f < he.num_faces(); ++f) {
    const int h = boundary_halfedge_on(he, loop_of, f, 0);
    if (h >= 0) {
      entered_by[size_t(f)] = h;
      queue.push_back(f);
    }
  }
  int last = -1;
  for (size_t head = 0; head < queue.size() && last < 0; ++head) {
    const int f = queue[head];
    if (boundary_halfedge_on(he, loop_of, f, 1) >= 0) {
      last = f;
      break;
    }
    for (int h = 3 * f; h < 3 * f + 3; ++h) {
      const int t = he.twin[size_t(h)];
      if (t < 0 || entered_by[size_t(Halfedges::face(t))] != -2) continue;
      entered_by[size_t(Halfedges::face(t))] = t;
      queue.push_back(Halfedges::face(t));
    }
  }
  if (last < 0) throw TopologyError("conformal: no path of faces joins the two boundary loops");
  DualCut cut;
  cut.kappa.assign(he.tail.size(), 0.0);
  cut.e1 = boundary_halfedge_on(he, loop_of, last, 1);
  cut.kappa[size_t(cut.e1)] = -1;
  for (int f = last;;) {
    const int entry = entered_by[size_t(f)];
    cut.kappa[size_t(entry)] += 1;
    if (he.is_boundary(entry)) {
      cut.e0 = entry;
      break;
    }
    cut.kappa[size_t(he.twin[size_t(entry)])] -= 1;
    f = Halfedges::face(he.twin[size_t(entry)]);
  }
  return cut;
}

}  // namespace colonflat::conformal
