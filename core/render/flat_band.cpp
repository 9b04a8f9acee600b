#include "core/render/flat_band.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "core/common/errors.hpp"

namespace colonflat::render {

namespace {

void check_width(double width_mm, const char* where) {
  if (!(width_mm > 0) || !std::isfinite(width_mm))
    throw InvalidInputError(std::string(where) + ": the rectangle's width " +
                            std::to_string(width_mm) + " mm is not positive and finite");
}

}  // namespace

double flat_band_mm(double width_mm) {
  check_width(width_mm, "the overlap band");
  return std::max(kFlatBandMinMm, kFlatBandFraction * width_mm);
}

double flat_wrap_u(double u, double width_mm) {
  check_width(width_mm, "wrapping u");
  if (!std::isfinite(u)) throw InvalidInputError("wrapping u: u is not finite");
  if (u >= 0 && u <= width_mm) return u;
  const double wrapped = u - std::floor(u / width_mm) * width_mm;
  return std::clamp(wrapped, 0.0, width_mm);  // rounding may land a hair outside
}

std::optional<double> flat_twin_u(double u, double width_mm) {
  const double band = flat_band_mm(width_mm);
  if (!(u >= 0 && u <= width_mm))
    throw InvalidInputError("the twin of u = " + std::to_string(u) + " mm: u is outside [0, " +
                            std::to_string(width_mm) + "]");
  if (u <= band) return u + width_mm;
  if (u >= width_mm - band) return u - width_mm;
  return std::nullopt;
}

std::vector<FlatPeriodicPiece> flat_periodic_pieces(double u0, double u1, double width_mm) {
  check_width(width_mm, "the periodic pieces of a u range");
  if (!(std::isfinite(u0) && std::isfinite(u1) && u0 < u1 && u1 - u0 <= 3 * width_mm))
    throw InvalidInputError("the u range [" + std::to_string(u0) + ", " + std::to_string(u1) +
                            "] mm is empty, not finite or longer than three times the width " +
                            std::to_string(width_mm) + " mm");
  std::vector<FlatPeriodicPiece> pieces;
  const int first = int(std::floor(u0 / width_mm)), last = int(std::ceil(u1 / width_mm)) - 1;
  for (int k = first; k <= last; ++k) {
    const double shift = double(k) * width_mm;
    const double a = std::max(u0 - shift, 0.0), b = std::min(u1 - shift, width_mm);
    if (b > a) pieces.push_back({a, b, k});
  }
  return pieces;
}

}  // namespace colonflat::render
