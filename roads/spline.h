// Catmull-Rom centerlines: the thesis's uniform form with tension, and the
// centripetal form (no cusps or self-intersections inside a segment), with
// arc-length sampling and frames.
#pragma once
#include <array>
#include <vector>

namespace worldsmith::roads {

using Vec2 = std::array<double, 2>;  // metres, X east, Y north

// alpha: 0 uniform, 0.5 centripetal, 1 chordal (Yuksel et al.'s parametrisation).
struct SplineOptions {
  double alpha = 0.5;
  // The thesis's matrix form: tension tau (0.5 is classic Catmull-Rom). Used when alpha == 0.
  double tension = 0.5;
  // How the ends are made: reflect the second point through the first (the
  // curve starts heading to the second point), or, as the thesis did, use the
  // first and last control points only as tangent guides (not passed through).
  enum class Ends { reflect, guides } ends = Ends::reflect;
};

struct SplineSample {
  Vec2 position;
  Vec2 tangent;            // unit
  Vec2 normal;             // unit, the tangent turned left (west of a road heading north)
  double distance = 0.0;   // arc length from the start, metres
  double curvature = 0.0;  // signed, 1/m, positive turning left
};

// Douglas-Peucker: the indices of the points an open polyline keeps within
// `tolerance` metres, both ends included (at least two points).
std::vector<int> simplify_polyline(const std::vector<Vec2>& points, double tolerance);

class CatmullRom {
 public:
  // At least two points (three with Ends::guides); consecutive points must differ.
  // Throws std::invalid_argument otherwise.
  CatmullRom(std::vector<Vec2> points, SplineOptions options = {});

  int segments() const { return int(segments_.size()); }
  Vec2 position(int segment, double t) const;    // t in [0, 1]
  Vec2 derivative(int segment, double t) const;  // d/dt
  Vec2 second_derivative(int segment, double t) const;
  double length() const { return cumulative_.back(); }
  // The point at arc length s (clamped to the curve).
  SplineSample at_distance(double s) const;
  // Samples every `spacing` metres from the start; the end is always included.
  std::vector<SplineSample> sample(double spacing) const;

 private:
  struct Segment {
    std::array<Vec2, 4> p;       // the four control points
    std::array<double, 4> knot;  // their parameters (alpha > 0) or 0,1,2,3
    std::array<Vec2, 4> cubic;   // the uniform matrix form's coefficients (alpha == 0)
    std::vector<double> arc;     // arc length at t = k / kSteps
  };
  static constexpr int kSteps = 64;
  double segment_t(int segment, double s_in_segment) const;
  SplineOptions options_;
  std::vector<Segment> segments_;
  std::vector<double> cumulative_;  // arc length at each segment start, and the total
};

}  // namespace worldsmith::roads
