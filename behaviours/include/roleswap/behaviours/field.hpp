// Places on the field derived from FieldParams: goals, penalty box, penalty spots, danger zones.
#pragma once

#include <array>

#include "roleswap/behaviours/geometry.hpp"
#include "roleswap/behaviours/params.hpp"

namespace roleswap::behaviours {

/// Which half of the game a field player is playing: the floater switches between them (paper IV).
enum class SubRole : std::uint8_t { halfback = 0, forward = 1 };

inline constexpr std::string_view to_string(SubRole s) {
  return s == SubRole::halfback ? "halfback" : "forward";
}

class Field {
 public:
  explicit Field(const FieldParams& p) : p_(p) {}
  const FieldParams& params() const { return p_; }

  double half_length() const { return p_.length / 2; }
  double half_width() const { return p_.width / 2; }
  Vec2 our_goal() const { return {-half_length(), 0.0}; }
  Vec2 their_goal() const { return {half_length(), 0.0}; }
  Rect bounds() const { return {-half_length(), half_length(), -half_width(), half_width()}; }
  /// Our penalty box (the defence area of the 10 s rule).
  Rect penalty_box() const {
    return {-half_length(), -half_length() + p_.penalty_box_depth, -p_.penalty_box_width / 2,
            p_.penalty_box_width / 2};
  }

  /// The nine penalty spots (paper V.B): left, centre and right on the centre line and 2 m in front
  /// of each goal. Index = 3 * column + lane, column 0 our end, 1 centre line, 2 their end; lane 0
  /// left (+y), 1 centre, 2 right (-y).
  std::array<Vec2, 9> penalty_spots() const {
    std::array<Vec2, 9> spots{};
    const double xs[3] = {-half_length() + p_.penalty_spot_distance, 0.0,
                          half_length() - p_.penalty_spot_distance};
    const double ys[3] = {p_.penalty_spot_lateral, 0.0, -p_.penalty_spot_lateral};
    for (int c = 0; c < 3; ++c)
      for (int l = 0; l < 3; ++l) spots[static_cast<std::size_t>(3 * c + l)] = {xs[c], ys[l]};
    return spots;
  }

  /// Defensive zone: our half. Offensive zone: their half (paper IV).
  bool in_defensive_zone(const Vec2& p) const { return p.x() < 0.0; }
  bool in_offensive_zone(const Vec2& p) const { return p.x() >= 0.0; }
  /// The upper half of the offensive zone: the quarter of the field nearest their goal (paper VII.B).
  bool in_upper_offensive_zone(const Vec2& p) const { return p.x() >= half_length() / 2; }

  /// Danger zones (paper Fig. 2), extended past the field lines by zone_margin.
  Rect goalie_zone() const {
    return {-half_length() - p_.zone_margin, -half_length() + p_.goalie_zone_depth,
            -p_.goalie_zone_half_width, p_.goalie_zone_half_width};
  }
  Rect halfback_zone() const {
    return {-half_length() - p_.zone_margin, 0.0, -half_width() - p_.zone_margin,
            half_width() + p_.zone_margin};
  }
  Rect forward_zone() const {
    return {0.0, half_length() + p_.zone_margin, -half_width() - p_.zone_margin,
            half_width() + p_.zone_margin};
  }
  Rect zone_of(SubRole s) const { return s == SubRole::halfback ? halfback_zone() : forward_zone(); }

  /// Homebases (paper IV, V.B). The goalie's is fixed; the others choose among these.
  Vec2 goalie_home() const { return {-half_length() + p_.goalie_home_offset, 0.0}; }
  /// Halfway down the defensive zone on the given side (centre is treated as right).
  Vec2 halfback_home(Side s) const {
    return {-half_length() / 2, s == Side::left ? p_.halfback_home_lateral : -p_.halfback_home_lateral};
  }
  /// The forward's three: the centre spot, the far-left and the far-right penalty spot (Fig. 2).
  std::array<Vec2, 3> forward_homes() const {
    const auto spots = penalty_spots();
    return {spots[4], spots[6], spots[8]};
  }

  /// Which side of our goal a point is on, for goalie messages.
  Side side_of(const Vec2& p) const {
    if (p.y() > p_.centre_half_width) return Side::left;
    if (p.y() < -p_.centre_half_width) return Side::right;
    return Side::centre;
  }

 private:
  FieldParams p_;
};

}  // namespace roleswap::behaviours
